"""Shared fixtures: a CLI runner, spec files in tmp_path, and one tiny completed run."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from sphstudy.cli import app
from tiny_specs import tiny_spec, write_spec


@pytest.fixture
def cli() -> Callable[..., Any]:
    """`cli("run", spec, "-o", out)`: invoke the typer app in-process; returns the result."""
    runner = CliRunner()

    def invoke(*args: Any) -> Any:
        return runner.invoke(app, [str(a) for a in args])

    return invoke


@pytest.fixture
def spec_file(tmp_path: Path) -> Callable[..., Path]:
    """`spec_file(data, name="spec.yaml")`: write a spec dict (or raw YAML text) to tmp_path."""

    def write(data: dict[str, Any] | str, name: str = "spec.yaml") -> Path:
        path = tmp_path / name
        if isinstance(data, str):
            path.write_text(data, encoding="utf-8")
            return path
        return write_spec(path, data)

    return write


@pytest.fixture(scope="session")
def tiny_result(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """(result file, spec dict) of one `sphstudy run` of `tiny_spec()`, shared by the session."""
    directory = tmp_path_factory.mktemp("tiny_result")
    data = tiny_spec()
    spec = write_spec(directory / "tiny.yaml", data)
    out = directory / "tiny.nc"
    result = CliRunner().invoke(app, ["run", str(spec), "-o", str(out), "-q"])
    assert result.exit_code == 0, result.output
    return out, data
