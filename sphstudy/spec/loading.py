"""Read, validate and write run specs as YAML.

Every failure (a missing file, bad YAML, a top level that is not a mapping,
a key given twice in one mapping, an invalid field) is a `SpecError` naming
the file, so the CLI can print it and stop without a traceback.

YAML is read with `SpecLoader`, PyYAML's safe loader with two changes:

- numbers in exponent notation without a dot or an exponent sign (`1e5`,
  `2.75e9`, `5e-7`) are floats, as in YAML 1.2, not the strings YAML 1.1
  makes of them;
- a key given twice in one mapping (two regions of the same name) is an
  error naming the key, its path and both lines, not a silent overwrite.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

from .errors import SpecError, from_validation_error
from .models import RunSpec

M = TypeVar("M", bound=pydantic.BaseModel)

__all__ = ["SpecDumper", "SpecLoader", "dump_spec", "load_spec", "load_yaml", "parse_spec"]

_FLOAT_TAG = "tag:yaml.org,2002:float"
_MERGE_TAG = "tag:yaml.org,2002:merge"

#: YAML 1.1's float pattern with the dot and the exponent sign made optional
#: (`1e5`, `2.75e9`, `.5e3`); a plain integer still has no exponent, so it stays an int.
_FLOAT = re.compile(
    r"""^(?:
        [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
      | [-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
      | [-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
      | [-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
      | [-+]?\.(?:inf|Inf|INF)
      | \.(?:nan|NaN|NAN)
    )$""",
    re.X,
)


class SpecLoader(yaml.SafeLoader):
    """Safe YAML loader reading `1e5`-style numbers as floats (see the module docstring)."""


class SpecDumper(yaml.SafeDumper):
    """Safe YAML dumper that quotes strings `SpecLoader` would read as numbers (`"1e5"`)."""


# Replace the float resolver in place (same position, so int still comes after it).
for _cls in (SpecLoader, SpecDumper):
    _cls.yaml_implicit_resolvers = {
        first: [(tag, _FLOAT if tag == _FLOAT_TAG else regexp) for tag, regexp in resolvers]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    for _first in "-+0123456789.":
        _resolvers = _cls.yaml_implicit_resolvers.setdefault(_first, [])
        if not any(tag == _FLOAT_TAG for tag, _ in _resolvers):
            _resolvers.insert(0, (_FLOAT_TAG, _FLOAT))


def load_yaml(text: str, source: str | None = None) -> Any:
    """Parse YAML `text` with `SpecLoader`; raise `SpecError` on bad YAML or duplicate keys."""
    loader = SpecLoader(text)
    try:
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            problems = list(_duplicate_keys(loader, node))
            if problems:
                raise SpecError(problems, source)
            return loader.construct_document(node)
        except yaml.YAMLError as exc:
            raise SpecError([("", _yaml_reason(exc))], source) from None
        except (ValueError, OverflowError) as exc:  # `2024-13-45`, `!!float abc`, ...
            raise SpecError([("", f"invalid YAML value: {exc}")], source) from None
    finally:
        loader.dispose()


def _duplicate_keys(loader: SpecLoader, root: yaml.Node) -> Iterator[tuple[str, str]]:
    """(path, reason) for every key given twice in one mapping, walking the composed tree.

    Keys are compared as the values they construct to (so `1` and `0x1` collide, as they
    would in the dict); merge keys (`<<`) are left alone, since they may be overridden.
    """
    seen_nodes: set[int] = set()
    stack: list[tuple[yaml.Node, tuple[str | int, ...]]] = [(root, ())]
    while stack:
        node, loc = stack.pop()
        if id(node) in seen_nodes:  # an alias of a node already walked (or a cycle)
            continue
        seen_nodes.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((item, (*loc, index)) for index, item in reversed(list(enumerate(node.value))))
        elif isinstance(node, yaml.MappingNode):
            first_line: dict[Any, int] = {}
            children = []
            for key_node, value_node in node.value:
                if key_node.tag == _MERGE_TAG or not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = loader.construct_object(key_node)
                mark = key_node.start_mark
                line = mark.line + 1
                try:
                    earlier = first_line.get(key)
                except TypeError:  # unhashable: construction reports it
                    continue
                if earlier is not None:
                    path = ".".join(str(part) for part in (*loc, key))
                    yield path, (f"duplicate key {key!r} at line {line}, column "
                                 f"{mark.column + 1} (already given at line {earlier})")
                else:
                    first_line[key] = line
                children.append((value_node, (*loc, key)))
            stack.extend(reversed(children))


def read_text(path: str | Path, what: str = "spec") -> str:
    """The UTF-8 text of `path`, or a `SpecError` naming the file and why it cannot be read."""
    source = str(path)
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError([("", "file not found")], source) from None
    except IsADirectoryError:
        raise SpecError([("", f"is a directory, not a {what} file")], source) from None
    except UnicodeDecodeError as exc:
        raise SpecError([("", f"not UTF-8 text ({exc.reason} at byte {exc.start})")], source) from None
    except OSError as exc:
        raise SpecError([("", f"cannot read the file: {exc.strerror or exc}")], source) from None


def load_spec(path: str | Path) -> RunSpec:
    """Read a YAML run spec from `path` and validate it."""
    source = str(path)
    text = read_text(path)
    return parse_spec(load_yaml(text, source), source)


def validate_mapping(model: type[M], data: Any, source: str | None, kind: str) -> M:
    """`data` (parsed YAML) validated as a `model`, the `kind` of file it is (``spec``,
    ``study``, ``fit``); a `SpecError` with field paths, `source` naming the file."""
    if not isinstance(data, dict):
        what = "the file is empty" if data is None else f"got {_kind(data)}"
        raise SpecError([("", f"expected a mapping of {kind} fields at top level; {what}")],
                        source)
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise from_validation_error(exc, source, data) from None


def parse_spec(data: Any, source: str | None = None) -> RunSpec:
    """Validate already-parsed spec data (a mapping); `source` names it in errors."""
    return validate_mapping(RunSpec, data, source, "spec")


def dump_spec(spec: RunSpec) -> str:
    """The full spec (defaults included) as YAML text that `parse_spec` reads back."""
    data = spec.model_dump(mode="json", by_alias=True)
    # Innermost lists and mappings in flow style: `velocity: [0.0, 100000.0, 0.0]`.
    return yaml.dump(data, Dumper=SpecDumper, sort_keys=False, allow_unicode=True,
                     default_flow_style=None)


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
