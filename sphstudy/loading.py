"""Read, validate and write run specs as YAML.

Every failure (a missing file, bad YAML, a top level that is not a mapping,
an invalid field) is a `SpecError` naming the file, so the CLI can print it
and stop without a traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pydantic
import yaml

from .errors import SpecError, from_validation_error
from .spec import RunSpec

__all__ = ["dump_spec", "load_spec", "parse_spec"]


def load_spec(path: str | Path) -> RunSpec:
    """Read a YAML run spec from `path` and validate it."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError([("", "file not found")], source) from None
    except IsADirectoryError:
        raise SpecError([("", "is a directory, not a spec file")], source) from None
    except UnicodeDecodeError as exc:
        raise SpecError([("", f"not UTF-8 text ({exc.reason} at byte {exc.start})")], source) from None
    except OSError as exc:
        raise SpecError([("", f"cannot read the file: {exc.strerror or exc}")], source) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise SpecError([("", _yaml_reason(exc))], source) from None
    return parse_spec(data, source)


def parse_spec(data: Any, source: str | None = None) -> RunSpec:
    """Validate already-parsed spec data (a mapping); `source` names it in errors."""
    if not isinstance(data, dict):
        what = "the file is empty" if data is None else f"got {_kind(data)}"
        raise SpecError([("", f"expected a mapping of spec fields at top level; {what}")], source)
    try:
        return RunSpec.model_validate(data)
    except pydantic.ValidationError as exc:
        raise from_validation_error(exc, source, data) from None


def dump_spec(spec: RunSpec) -> str:
    """The full spec (defaults included) as YAML text that `parse_spec` reads back."""
    data = spec.model_dump(mode="json", by_alias=True)
    # Innermost lists and mappings in flow style: `velocity: [0.0, 100000.0, 0.0]`.
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, default_flow_style=None)


def _yaml_reason(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    detail = f"{problem} ({context})" if context else problem
    if mark is None:
        return f"invalid YAML: {detail}"
    return f"invalid YAML at line {mark.line + 1}, column {mark.column + 1}: {detail}"


def _kind(data: Any) -> str:
    if isinstance(data, list):
        return "a list"
    if isinstance(data, str):
        return "a string"
    return f"a {type(data).__name__}"
