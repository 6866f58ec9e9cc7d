"""The claims of docs/threat-model.md that no other test holds: inputs cannot run code,
and a run or a study writes only under its output."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml

from sphstudy.io.sphinx import import_deck
from sphstudy.spec import SpecError
from sphstudy.spec.loading import load_yaml
from sphstudy.study import load_study
from test_study import write_study
from tiny_specs import tiny_spec, write_spec

#: YAML tags that would construct Python objects (and so run code) in an unsafe loader.
PYTHON_TAGS = [
    "!!python/object/apply:os.system ['touch {marker}']",
    "!!python/object/new:subprocess.Popen [['touch', '{marker}']]",
    "!!python/name:os.system",
]


@pytest.mark.parametrize("tag", PYTHON_TAGS)
def test_a_python_tag_in_a_spec_or_study_runs_nothing(tmp_path, tag):
    marker = tmp_path / "marker"
    value = tag.format(marker=marker)
    with pytest.raises(SpecError, match="could not determine a constructor"):
        load_yaml(f"title: {value}\n", "spec.yaml")
    study = tmp_path / "study.yaml"
    study.write_text(f"base: base.yaml\naxes:\n  - field: title\n    values: [{value}]\n",
                     encoding="utf-8")
    write_spec(tmp_path / "base.yaml", tiny_spec())
    with pytest.raises(SpecError):
        load_study(study)
    assert not marker.exists()


def test_a_deck_cannot_name_a_file_to_read(tmp_path):
    """A deck has no include: a statement naming a file is an unknown keyword."""
    with pytest.raises(SpecError, match="unknown keyword"):
        import_deck("include /etc/passwd;\n", "deck.sphinx")


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def test_a_run_writes_only_its_result(tmp_path, spec_file, cli):
    spec = spec_file(tiny_spec(control={"max_steps": 30}))
    before = _tree(tmp_path)
    result = cli("run", spec, "-o", tmp_path / "out.nc", "-q")
    assert result.exit_code == 0, result.output
    assert _tree(tmp_path) - before == {"out.nc"}


def test_a_study_writes_only_under_its_folder(tmp_path, cli):
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    path = write_study(inputs, [{"field": "coupling.mode", "values": ["partial"]},
                                {"field": "coupling.factor", "values": [0.0, 0.5]}],
                       base=tiny_spec(control={"max_steps": 20}))
    before = _tree(tmp_path)
    result = cli("study", path, "-o", tmp_path / "out", "--workers", "1", "-q")
    assert result.exit_code == 0, result.output
    written = _tree(tmp_path) - before
    assert written and all(name == "out" or name.startswith(f"out{os.sep}") for name in written)
    cases = {Path(name).name for name in written if name.startswith(f"out{os.sep}cases{os.sep}")}
    assert len(cases) == 2 and all(len(n) == len("0123456789abcdef.nc") for n in cases)


def test_names_that_reach_file_and_group_names_are_plain_identifiers(spec_file, cli):
    """Region, group and probe names become netCDF group and variable names: a name
    with a path separator or a parent reference is refused."""
    for bad in ("../x", "a/b", ".hidden", ""):
        data = tiny_spec()
        data["output"]["probes"][0]["name"] = bad
        result = cli("validate", spec_file(yaml.safe_dump(data)))
        assert result.exit_code == 1 and "output.probes.0.name" in result.output, bad
