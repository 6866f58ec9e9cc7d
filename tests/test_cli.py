"""The `sphstudy` command line: validate, run, schema; malformed specs; the result file."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr
import yaml

import sphstudy
from sphstudy.spec.errors import SpecError
from sphstudy.spec.loading import dump_spec, load_spec, load_yaml, parse_spec
from sphstudy.schema import render_schemas
from tiny_specs import drop, put, tiny_1d_spec, tiny_spec

REPO = Path(__file__).resolve().parents[1]


def _duplicate_region_text() -> tuple[str, int]:
    """tiny_spec as YAML with the `target` region renamed `flyer`: (text, line of the repeat)."""
    text = yaml.safe_dump(tiny_spec(), sort_keys=False)
    assert text.index("\n  target:\n") < text.index("\ngroups:")  # the region comes first
    text = text.replace("\n  target:\n", "\n  flyer:\n", 1)
    lines = text.splitlines()
    second = [n for n, line in enumerate(lines, 1) if line == "  flyer:"][1]
    return text, second


DUPLICATE_TEXT, DUPLICATE_LINE = _duplicate_region_text()

#: (id, the file's content: a spec dict or raw YAML, field path ("" for the file), reason).
MALFORMED: list[tuple[str, Callable[[], dict[str, Any] | str], str, str]] = [
    ("unknown key", lambda: put(tiny_spec(), "regions.flyer.densty", 2.7),
     "regions.flyer.densty", "Extra inputs are not permitted"),
    ("zero density", lambda: put(tiny_spec(), "regions.flyer.density", 0),
     "regions.flyer.density", "greater than 0"),
    ("negative c0", lambda: put(tiny_spec(), "materials.eos.al.c0", -5.24e5),
     "materials.eos.al.c0", "greater than 0"),
    ("negative yield", lambda: put(tiny_spec(), "materials.strength.al.yield", -1.0),
     "materials.strength.al.yield", "greater than or equal to 0"),
    ("zero spacing", lambda: put(tiny_spec(), "particles.spacing", 0.0),
     "particles.spacing", "greater than 0"),
    ("negative max_time", lambda: put(tiny_spec(), "control.max_time", -1.0e-6),
     "control.max_time", "greater than 0"),
    ("non-finite c0", lambda: "c0: .inf".join(yaml.safe_dump(tiny_spec(), sort_keys=False)
                                              .split("c0: 524000.0")),
     "materials.eos.al.c0", "finite number"),
    ("unknown eos name", lambda: put(tiny_spec(), "regions.flyer.eos", "steel"),
     "regions.flyer.eos", "unknown eos 'steel'"),
    ("unknown strength name", lambda: put(tiny_spec(), "regions.target.strength", "steel"),
     "regions.target.strength", "unknown strength model 'steel'"),
    ("unknown region in a group", lambda: put(tiny_spec(), "groups.flyer", ["flier"]),
     "groups.flyer.0", "unknown region 'flier'"),
    ("region in two groups", lambda: put(tiny_spec(), "groups.both", ["flyer"]),
     "groups.both", "already in group 'flyer'"),
    ("region receives no particle",  # between lattice points 0.575 and 0.625
     lambda: put(tiny_spec(), "regions.speck", {
         "shape": {"type": "box", "lower": [0.6, 0.6], "upper": [0.61, 0.61]},
         "density": 2.7, "eos": "al"}),
     "regions.speck", "receives no particle"),
    ("overlap at equal priority",
     lambda: put(tiny_spec(), "regions.target.shape.lower", [-0.1, 0.0]),
     "regions.target", "overlaps region 'flyer' with the same priority"),
    ("spacing too fine for memory", lambda: put(tiny_spec(), "particles.spacing", 1.0e-6),
     "particles.spacing", "cannot fit in memory"),
    ("nparticles too many for memory",
     lambda: put(tiny_spec(), "particles", {"nparticles": 10**9}),
     "particles.nparticles", "cannot fit in memory"),
    ("spacing whose square underflows", lambda: put(tiny_spec(), "particles.spacing", 1e-200),
     "particles.spacing", "gives about 1.01e+304 particles, which cannot fit"),
    ("spacing whose square overflows", lambda: put(tiny_spec(), "particles.spacing", 1e200),
     "regions.flyer", "receives no particle"),
    ("sphere whose area overflows", lambda: put(tiny_spec(), "regions.ball", {
        "shape": {"type": "sphere", "radius": 1e160}, "density": 2.7, "eos": "al"}),
     "regions.ball.shape", "is too large: its size overflows a double"),
    ("translate beyond a double", lambda: put(tiny_spec(), "regions.flyer.transforms",
                                              [{"translate": [1e308, 0.0]}, {"translate": [1e308, 0.0]}]),
     "regions.flyer", "its bounding box overflows a double"),
    ("regions too far apart for the lattice",
     lambda: put(tiny_spec(), "regions.flyer.transforms", [{"translate": [-1e7, 0.0]}]),
     "regions", "lattice points at spacing 0.05, more than the 200000000 particles"),
    ("c0 whose square overflows", lambda: put(tiny_spec(), "materials.eos.al.c0", 1e300),
     "regions.flyer", "signal speed sqrt(c0² + 4 G / 3 ρ0) that overflows a double"),
    ("both spacing and nparticles", lambda: put(tiny_spec(), "particles.nparticles", 200),
     "particles", "give exactly one of nparticles or spacing"),
    ("dimension 4", lambda: put(tiny_spec(), "dimension", 4),
     "dimension", "dimension must be 1, 2 or 3, not 4"),
    ("2D boxes in 3D", lambda: put(tiny_spec(), "dimension", 3),
     "regions.flyer.shape.lower", "a box needs 3 components per corner in 3D, got 2"),
    ("axisymmetric geometry in 1D", lambda: put(tiny_1d_spec(), "geometry", "axisymmetric"),
     "geometry", "axisymmetric geometry needs dimension 2 (r-z), not 1"),
    ("disconnects without groups",
     lambda: put(put(tiny_spec(), "groups", {}), "coupling.disconnect_objects", True),
     "coupling", "need at least two groups"),
    ("factor naming an unknown group",
     lambda: put(put(tiny_spec(), "coupling.disconnect_objects", True),
                 "coupling.factors", [{"groups": ["flyer", "nose"], "factor": 0.5}]),
     "coupling.factors.0.groups.1", "unknown group 'nose'"),
    ("missing control", lambda: drop(tiny_spec(), "control"), "control", "Field required"),
    ("strength variable without strength",
     lambda: drop(drop(tiny_spec(), "regions.flyer.strength"), "regions.target.strength"),
     "output.probes.0.variables.1", "'sqrt_J2' needs a region with strength"),
    ("yaml syntax error", lambda: "dimension: 2\nregions: {flyer: [1, 2}\n",
     "", "invalid YAML at line 2"),
    ("top level is a list", lambda: "- dimension\n- 2\n",
     "", "expected a mapping of spec fields at top level; got a list"),
    ("empty file", lambda: "", "", "the file is empty"),
    ("duplicate region key", lambda: DUPLICATE_TEXT,
     "regions.flyer", f"duplicate key 'flyer' at line {DUPLICATE_LINE}"),
]


def test_malformed_cases_are_distinct():
    contents = [make() for _, make, _, _ in MALFORMED]
    texts = [c if isinstance(c, str) else json.dumps(c, sort_keys=True) for c in contents]
    assert len(set(texts)) == len(texts) >= 12
    assert len({(path, reason) for _, _, path, reason in MALFORMED}) == len(MALFORMED)


def _write(tmp_path: Path, content: dict[str, Any] | str) -> Path:
    path = tmp_path / "bad.yaml"
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_text(yaml.safe_dump(content, sort_keys=False), encoding="utf-8")
    return path


def _assert_names_the_problem(output: str, path: Path, field: str, reason: str) -> None:
    prefix = f"{path}: {field}: " if field else f"{path}: "
    lines = [line for line in output.splitlines() if prefix in line and reason in line]
    assert lines, f"no line with {prefix!r} and {reason!r} in:\n{output}"
    assert "Traceback" not in output


@pytest.mark.parametrize("make, field, reason",
                         [case[1:] for case in MALFORMED], ids=[case[0] for case in MALFORMED])
def test_validate_refuses_malformed_spec(tmp_path, cli, make, field, reason):
    bad = _write(tmp_path, make())
    result = cli("validate", bad)
    assert result.exit_code == 1, result.output
    _assert_names_the_problem(result.output, bad, field, reason)
    assert "valid;" not in result.output


@pytest.mark.parametrize("make, field, reason",
                         [case[1:] for case in MALFORMED], ids=[case[0] for case in MALFORMED])
def test_run_of_malformed_spec_writes_nothing(tmp_path, cli, make, field, reason):
    bad = _write(tmp_path, make())
    out = tmp_path / "out.nc"
    result = cli("run", bad, "-o", out, "-q")
    assert result.exit_code == 1, result.output
    _assert_names_the_problem(result.output, bad, field, reason)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]  # no result, temp or restart


def test_every_spec_problem_is_reported_at_once(tmp_path, cli):
    data = put(put(tiny_spec(), "regions.flyer.density", -1.0), "control.max_time", 0.0)
    bad = _write(tmp_path, data)
    result = cli("validate", bad)
    assert result.exit_code == 1
    _assert_names_the_problem(result.output, bad, "regions.flyer.density", "greater than 0")
    _assert_names_the_problem(result.output, bad, "control.max_time", "greater than 0")


def test_missing_spec_file(tmp_path, cli):
    result = cli("validate", tmp_path / "nope.yaml")
    assert result.exit_code == 1
    assert f"{tmp_path / 'nope.yaml'}: file not found" in result.output


def test_error_lines_are_printed_verbatim(tmp_path, cli):
    bad = tmp_path / "case[old].yaml"
    bad.write_text(yaml.safe_dump(put(tiny_spec(), "regions.flyer.density", 0)))
    result = cli("validate", bad)
    assert result.exit_code == 1
    assert f"{bad}: regions.flyer.density: Input should be greater than 0" in result.output


# --- good specs ----------------------------------------------------------------

EXPONENT_YAML = """\
title: tiny 2D block impact
dimension: 2
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e5, s: 1.55, gamma0: 2.1, solid_density: 2.7, pmin: -6e9}
  strength:
    al: {model: elastic_perfectly_plastic, shear_modulus: 2.65e11, yield: 2.75e9}
regions:
  flyer: {shape: {type: box, lower: [-0.5, 0], upper: [0, 0.5]}, density: 2.7,
          velocity: [2e4, 0], eos: al, strength: al}
  target: {shape: {type: box, lower: [0, 0], upper: [0.5, 0.5]}, density: 2.7, eos: al,
           strength: al}
groups: {flyer: [flyer], target: [target]}
particles: {spacing: 5e-2}
control: {max_time: 5e-6}
output:
  probes: [{name: interface, position: [0.025, 0.225], variables: [pressure, sqrt_J2]}]
  snapshots: {interval: 1.25e-6, variables: [pressure, density]}
  restart: {interval: 8e-7}
"""


def test_validate_good_spec_prints_particle_count(spec_file, cli):
    path = spec_file(tiny_spec())
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert f"{path}: valid run spec; 200 particles" in result.output
    assert "flyer 100" in result.output and "target 100" in result.output


def test_exponent_numbers_without_dot_or_sign_are_numbers(spec_file, cli):
    # YAML 1.1 (PyYAML's default) reads 5e-6 and 2.75e9 as strings; the spec loader must not.
    assert isinstance(yaml.safe_load("x: 2.75e9")["x"], str)  # the problem being fixed
    data = load_yaml(EXPONENT_YAML)
    assert data["materials"]["strength"]["al"]["yield"] == 2.75e9
    assert isinstance(data["control"]["max_time"], float)
    assert isinstance(data["materials"]["eos"]["al"]["c0"], float)
    assert data["regions"]["flyer"]["velocity"] == [2.0e4, 0]
    path = spec_file(EXPONENT_YAML)
    assert load_spec(path) == parse_spec(tiny_spec())
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert "200 particles" in result.output


def test_exponent_integer_count_is_accepted(spec_file, cli):
    text = EXPONENT_YAML.replace("particles: {spacing: 5e-2}", "particles: {nparticles: 2e2}")
    result = cli("validate", spec_file(text))
    assert result.exit_code == 0, result.output
    assert "200 particles" in result.output


def test_yaml_resolution_is_otherwise_unchanged():
    data = load_yaml("a: 12\nb: 1.5\nc: 0x1F\nd: .inf\ne: '1e5'\nf: 1e\ng: e5\nh: yes\ni: ~\n")
    assert data["a"] == 12 and isinstance(data["a"], int)
    assert data["b"] == 1.5 and data["c"] == 31 and data["d"] == float("inf")
    assert data["e"] == "1e5" and data["f"] == "1e" and data["g"] == "e5"
    assert data["h"] is True and data["i"] is None


def test_dump_spec_quotes_strings_that_look_like_exponent_numbers():
    spec = parse_spec(tiny_spec(title="1e5"))
    assert parse_spec(load_yaml(dump_spec(spec))) == spec


def test_duplicate_keys_anywhere_are_errors_with_path_and_line():
    text = "output:\n  probes:\n    - {name: a, name: b}\nx: 1\nx: 2\n"
    with pytest.raises(SpecError) as info:
        load_yaml(text, "dup.yaml")
    problems = dict(info.value.problems)
    assert problems["output.probes.0.name"].startswith("duplicate key 'name' at line 3")
    assert problems["x"] == "duplicate key 'x' at line 5, column 1 (already given at line 4)"
    assert str(info.value).startswith("dup.yaml: ")


def test_yaml_merge_keys_may_override():
    assert load_yaml("a: &base {x: 1, y: 2}\nb:\n  <<: *base\n  x: 3\n")["b"] == {"x": 3, "y": 2}


def test_bad_yaml_value_is_a_spec_error():
    with pytest.raises(SpecError, match="invalid YAML value"):
        load_yaml("title: 2024-13-45\n", "s.yaml")


# --- run: overwrite, usage -----------------------------------------------------


def test_run_refuses_to_overwrite_without_flag(spec_file, cli, tmp_path):
    path = spec_file(tiny_spec(control={"max_steps": 3}))
    out = tmp_path / "out.nc"
    out.write_bytes(b"precious")
    result = cli("run", path, "-o", out, "-q")
    assert result.exit_code != 0
    assert "exists" in result.output and "--overwrite" in result.output
    assert out.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "spec.yaml"]

    result = cli("run", path, "-o", out, "-q", "--overwrite")
    assert result.exit_code == 0, result.output
    with xr.open_datatree(out) as tree:
        assert tree.attrs["status"] == "completed"
        assert tree.attrs["steps"] == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "spec.yaml"]


@pytest.mark.parametrize("args", [
    ["run", "SPEC"],  # no -o
    ["run", "SPEC", "-o"],  # -o without a value
    ["run", "SPEC", "-o", "OUT", "--frobnicate"],
    ["validate"],
    ["launch", "SPEC"],
])
def test_usage_errors_exit_2(spec_file, cli, tmp_path, args):
    path = spec_file(tiny_spec())
    result = cli(*[{"SPEC": path, "OUT": tmp_path / "out.nc"}.get(a, a) for a in args])
    assert result.exit_code == 2, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.yaml"]


# --- schema --------------------------------------------------------------------


def test_schema_command_writes_the_schema(tmp_path, cli):
    target = tmp_path / "deep" / "schemas"
    result = cli("schema", "-d", target)
    assert result.exit_code == 0, result.output
    path = target / "run_spec.schema.json"
    assert str(path) in result.output
    text = path.read_text(encoding="utf-8")
    assert text == render_schemas()["run_spec.schema.json"]
    schema = json.loads(text)
    assert "regions" in schema["properties"] and "dimension" in schema["required"]


def test_committed_schemas_are_current():
    """Fails when a spec model changes without `sphstudy schema` (run at the repo root)."""
    committed = {p.name: p.read_text(encoding="utf-8") for p in (REPO / "schemas").glob("*.json")}
    expected = render_schemas()
    assert sorted(committed) == sorted(expected), "schemas/ has missing or extra files"
    for name, text in expected.items():
        assert committed[name] == text, f"schemas/{name} is stale: run `sphstudy schema`"


# --- the result file -------------------------------------------------------------

ROOT_ATTRS = ("Conventions", "title", "source", "history", "spec", "status")
HISTORY_VARIABLES = ("time", "total_mass", "total_momentum", "total_energy", "wall_time", "step")


def test_run_writes_a_self_describing_netcdf(tiny_result):
    out, data = tiny_result
    assert sorted(p.name for p in out.parent.iterdir()) == ["tiny.nc", "tiny.yaml"]
    with xr.open_datatree(out) as tree:
        attrs = tree.attrs
        for name in ROOT_ATTRS:
            assert name in attrs, name
        assert attrs["Conventions"].startswith("CF-")
        assert attrs["title"] == "tiny 2D block impact"
        assert attrs["source"] == f"sphstudy {sphstudy.__version__}"
        # `<ISO time>: <command line>` (in-process the command line is pytest's own argv)
        stamp, _, command = attrs["history"].partition(": ")
        assert stamp[:2] == "20" and "T" in stamp and command
        assert attrs["status"] == "completed"
        assert attrs["reason"] == ""
        assert attrs["nparticles"] == 200
        assert parse_spec(json.loads(attrs["spec"])) == parse_spec(data)
        assert sorted(tree.children) == ["history", "probes", "snapshots"]


def test_history_group(tiny_result):
    out, _ = tiny_result
    with xr.open_datatree(out) as tree:
        history = tree["history"].ds
        for name in HISTORY_VARIABLES:
            assert name in history.variables, name
            assert history[name].attrs.get("units"), name
            assert history[name].attrs.get("long_name"), name
        steps = history["step"].values
        assert steps[0] == 0 and np.all(np.diff(steps) == 1)  # interval 0: every step
        assert np.all(np.diff(history["time"].values) > 0)
        assert history["time"].values[-1] == pytest.approx(5.0e-6, rel=1e-12)
        assert history["time"].attrs["units"] == "s"
        assert history["total_momentum"].dims == ("time", "axis")
        mass = history["total_mass"].values
        np.testing.assert_allclose(mass, mass[0], rtol=1e-12)
        momentum = history["total_momentum"].values
        assert np.abs(momentum - momentum[0]).max() < 1e-9 * np.abs(momentum[0]).max()


def test_snapshots_hold_exactly_the_fixed_and_requested_variables(tiny_result):
    out, data = tiny_result
    with xr.open_datatree(out) as tree:
        snapshots = tree["snapshots"].ds
        requested = set(data["output"]["snapshots"]["variables"])
        assert set(snapshots.data_vars) == {"position", "velocity", "region", "group"} | requested
        assert snapshots.sizes["particle"] == 200
        assert snapshots["position"].dims == ("time", "particle", "axis")
        assert snapshots.sizes["time"] == 5  # t = 0, every 1.25 us, and the end
        assert sorted(set(snapshots["region"].values.tolist())) == [0, 1]
        for name in snapshots.data_vars:
            assert "units" in snapshots[name].attrs and "long_name" in snapshots[name].attrs, name


def test_probe_group(tiny_result):
    out, data = tiny_result
    (probe,) = data["output"]["probes"]
    with xr.open_datatree(out) as tree:
        group = tree["probes"][probe["name"]].ds
        assert set(group.data_vars) == set(probe["variables"])
        for name in probe["variables"]:
            assert group[name].dims == ("time",)
            assert group[name].attrs["units"] == "dyn cm-2"
        assert group.attrs["kind"] == "lagrangian"
        assert np.nanmax(np.abs(group["pressure"].values)) > 0  # the impact reaches it
        assert group.sizes["time"] == tree["history"].ds.sizes["time"]


def test_api_run_without_output_returns_the_same_tree(tiny_result, tmp_path):
    out, data = tiny_result
    tree = sphstudy.run(parse_spec(data))
    assert isinstance(tree, xr.DataTree)
    assert list(tmp_path.iterdir()) == []
    with xr.open_datatree(out) as written:
        assert type(written) is type(tree)
        assert {node.path for node in tree.subtree} == {node.path for node in written.subtree}
        for node in written.subtree:
            mine = tree[node.path].ds
            assert set(mine.variables) == set(node.ds.variables), node.path
            for name in node.ds.variables:
                if name != "wall_time":
                    np.testing.assert_array_equal(mine[name].values, node.ds[name].values)
        assert tree.attrs["status"] == written.attrs["status"] == "completed"
        assert tree.attrs["spec"] == written.attrs["spec"]


# --- validate takes any of the project's YAML files; no traceback reaches a user -----------


def test_validate_a_study_prints_its_cases_and_unique_runs_and_runs_nothing(tmp_path, cli):
    study = tmp_path / "study.yaml"
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(tiny_spec()), encoding="utf-8")
    study.write_text(yaml.safe_dump({
        "base": "base.yaml",
        "axes": [{"field": "coupling.mode", "values": ["welded", "partial"]},
                 {"field": "coupling.factor", "values": [0.0, 1.0]}]}), encoding="utf-8")
    before = sorted(tmp_path.iterdir())
    result = cli("validate", study)
    assert result.exit_code == 0, result.output
    assert f"{study}: valid study spec; 4 cases, 2 unique runs"  # partial at 1 is welded in result.output
    assert result.output.count("coupling.mode=") == 4  # one line a case, with its key
    assert "every unique run builds its particles" in result.output
    assert sorted(tmp_path.iterdir()) == before


def test_validate_a_study_names_the_first_case_whose_particles_fail(tmp_path, cli):
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(tiny_spec()), encoding="utf-8")
    study = tmp_path / "study.yaml"
    study.write_text(yaml.safe_dump({"base": "base.yaml", "axes": [
        {"field": "regions.target.shape.lower", "values": [[0.0, 0.0], [-0.2, 0.0]]}]}),
        encoding="utf-8")
    result = cli("validate", study)
    assert result.exit_code == 1, result.output
    assert (f"error: {study}: regions.target: case regions.target.shape.lower=[-0.2, 0.0]: "
            "overlaps region 'flyer'") in result.output


def test_validate_a_fit_spec(cli):
    path = REPO / "studies" / "weld_calibration.yaml"
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert f"{path}: valid fit spec; 7 fit(s) of coupling.factor" in result.output


def test_validate_the_disconnect_factor_study(cli):
    path = REPO / "studies" / "disconnect_factor.yaml"  # "axes: Extra inputs" before
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert "valid study spec" in result.output


def test_a_bug_is_one_line_and_exit_70_not_a_traceback(spec_file, cli, monkeypatch):
    import sphstudy.runner.scene

    def broken(spec):
        return 1 / 0

    monkeypatch.setattr(sphstudy.runner.scene, "build_scene", broken)
    result = cli("validate", spec_file(tiny_spec()))
    assert result.exit_code == 70
    assert result.output.startswith("error: internal error (ZeroDivisionError: division by zero)")
    assert "Traceback" not in result.output and len(result.output.strip().splitlines()) == 1


def test_a_study_of_more_than_10000_cases_asks_for_yes_before_anything_runs(tmp_path, cli):
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(tiny_spec()), encoding="utf-8")
    study = tmp_path / "study.yaml"
    study.write_text(yaml.safe_dump({"base": "base.yaml", "axes": [
        {"field": "regions.flyer.density", "linspace": {"start": 2.6, "stop": 2.8, "num": 101}},
        {"field": "regions.target.density", "linspace": {"start": 2.6, "stop": 2.8, "num": 100}},
    ]}), encoding="utf-8")
    result = cli("study", study, "-o", tmp_path / "out", "-q")
    assert result.exit_code == 1, result.output
    assert result.output == (f"error: {study}: the study has 10,100 cases, more than 10,000; "
                             "pass --yes to run them\n")
    assert not (tmp_path / "out").exists()


def test_report_and_plot_of_files_that_are_not_results_are_one_line(tmp_path, cli):
    (tmp_path / "study.nc").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(100))
    (tmp_path / "run.nc").write_text("not netCDF")
    for result in (cli("report", tmp_path), cli("plot", tmp_path / "run.nc")):
        assert result.exit_code == 1, result.output
        assert result.output.startswith("error: ") and "Traceback" not in result.output
        assert len(result.output.strip().splitlines()) == 1
