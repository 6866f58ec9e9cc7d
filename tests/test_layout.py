"""The architecture holds: no import cycles, reading results never loads numba, the
command line's start-up loads only what a command needs, the solver takes arrays only, every output variable's computation exists, and the
repository cites nothing outside itself."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from solver import derived
from sphstudy.variables import PARTICLE, SELECTABLE
from tiny_specs import put, tiny_spec

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("sphstudy", "solver")
#: What a citation of a file outside the repository looks like (spelt in two parts so
#: that this file does not match itself).
OUTSIDE = ("MODEL" + ".md", "../" + "shared", "shared" + "/reference")


def _modules():
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            parts = path.relative_to(REPO).with_suffix("").parts
            yield ".".join(parts[:-1] if parts[-1] == "__init__" else parts), path


def _imports(name, path):
    """Modules of the two packages that ``name`` imports at module level."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in tree.body:  # module level only: imports inside functions are deferred
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    known = dict(_modules())
    return {m for m in found if m in known and m != name}


def test_no_import_cycles():
    graph = {name: _imports(name, path) for name, path in _modules()}

    def parents(name):  # importing a.b.c runs a/__init__ and a/b/__init__ first
        parts = name.split(".")
        return {".".join(parts[:k]) for k in range(1, len(parts))} & graph.keys()

    edges = {n: {m for d in deps for m in {d} | parents(d)} - {n} - parents(n)
             for n, deps in graph.items()}
    state = {}

    def visit(node, stack):
        state[node] = "open"
        for nxt in edges[node]:
            if state.get(nxt) == "open":
                pytest.fail("import cycle: " + " -> ".join(stack[stack.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = "done"

    for node in edges:
        if node not in state:
            visit(node, [node])


@pytest.mark.parametrize("module", ["sphstudy.study.report", "sphstudy.plotting",
                                    "sphstudy.study.collect", "sphstudy.spec",
                                    "sphstudy.variables", "sphstudy.fit"])
def test_reading_specs_results_and_reports_never_loads_numba(module):
    code = f"import sys, {module}; sys.exit('numba' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


@pytest.mark.parametrize("args", [["--help"], ["validate", "{spec}"],
                                  ["run", "{spec}", "-o", "{out}", "-q"]])
def test_help_validate_and_run_load_neither_dask_nor_matplotlib(args, tmp_path):
    """Start-up: they need neither (nor xarray, whose reading of a file loads dask)."""
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(put(tiny_spec(), "control.max_steps", 1)), encoding="utf-8")
    argv = [a.format(spec=spec, out=tmp_path / "r.nc") for a in args]
    code = (f"import sys; sys.argv = ['sphstudy', *{argv!r}]\n"
            "from sphstudy.cli import app\n"
            "try:\n    app()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            "heavy = {m.split('.')[0] for m in sys.modules} & {'dask', 'matplotlib', 'xarray'}\n"
            "sys.exit(' '.join(sorted(heavy)) or None)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


def test_solver_takes_arrays_not_specs():
    for name, path in _modules():
        if name.startswith("solver"):
            text = path.read_text()
            for banned in ("pydantic", "xarray", "sphstudy"):
                assert f"import {banned}" not in text and f"from {banned}" not in text, name


def test_every_selectable_variable_has_a_solver_function():
    assert SELECTABLE and all(PARTICLE[n].compute in derived.COMPUTE for n in SELECTABLE)
    assert set(derived.COMPUTE) == {PARTICLE[n].compute for n in SELECTABLE}


def test_nothing_cites_files_outside_the_repository():
    tracked = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                             check=True).stdout.split()
    for name in tracked:
        path = REPO / name
        if name.startswith("docs/") or name.startswith("tests/data/") or not path.is_file():
            continue
        if path.suffix not in (".py", ".json", ".yaml", ".toml", ".md", ".cfg", ""):
            continue
        text = path.read_text(errors="replace")
        for needle in OUTSIDE:
            assert needle not in text, (name, needle)
