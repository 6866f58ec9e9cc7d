"""Fits: known parameters recovered (a disconnect factor, two parameters at once, one from
a noisy CSV record), reruns and killed fits recomputing nothing finished, refusals before
anything runs, units and reference files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from typer.testing import CliRunner

from sphstudy.cli import app
from sphstudy.fit import load_fit, open_fit, parse_fit, run_fit
from sphstudy.fit.load import FitParameter
from sphstudy.fit.search import Evaluation, FitResult
from sphstudy.fit.session import _best_of_all
from sphstudy.fit.quantities import UnitsError, conversion_factor
from sphstudy.spec.errors import SpecError
from sphstudy.study import CaseStore
from tiny_specs import merge, tiny_1d_spec, write_spec


def blocks_spec(factor: float) -> dict:
    """A 1D copper flyer onto two copper blocks in contact, in two groups: the releases
    from the flyer's back and from the back free surface meet at the blocks' interface
    and pull it apart, so the disconnect factor sets how fast the back block leaves
    (28 particles, 3 us)."""
    spec = tiny_1d_spec(
        materials={"eos": {"cu": {"pmin": -2.0e9}}},
        regions={"flyer": {"shape": {"type": "box", "lower": [-0.002], "upper": [0.0]},
                           "velocity": [300.0]},
                 "target": {"shape": {"type": "box", "lower": [0.0], "upper": [0.003]}},
                 "back": {"shape": {"type": "box", "lower": [0.003], "upper": [0.005]},
                          "density": 8930.0, "eos": "cu"}},
        groups={"front": ["flyer", "target"], "back": ["back"]},
        coupling={"mode": "partial", "factor": factor},
        particles={"spacing": 2.5e-4}, control={"max_time": 3.0e-6})
    spec["output"] = {}
    return spec


def probe_spec(velocity: float = 500.0, c0: float = 3940.0) -> dict:
    """A 1D copper flyer onto a copper target; a probe inside the target records the
    pressure pulse, whose height the velocity sets and whose arrival c0 (24 particles,
    1.2 us)."""
    spec = tiny_1d_spec(
        regions={"flyer": {"shape": {"type": "box", "lower": [-0.002], "upper": [0.0]},
                           "velocity": [velocity]},
                 "target": {"shape": {"type": "box", "lower": [0.0], "upper": [0.004]}}},
        materials={"eos": {"cu": {"c0": c0}}},
        particles={"spacing": 2.5e-4}, control={"max_time": 1.2e-6})
    spec["output"] = {"probes": [{"name": "inside", "position": [0.002],
                                  "variables": ["pressure"]}]}
    return spec


def write_fit(directory: Path, fit: dict, **specs: dict) -> Path:
    """Write each run spec as `<name>.yaml` and the fit as `fit.yaml`; return its path."""
    for name, spec in specs.items():
        write_spec(directory / f"{name}.yaml", spec)
    path = directory / "fit.yaml"
    path.write_text(yaml.safe_dump(fit, sort_keys=False), encoding="utf-8")
    return path


def probe_fit(**changes) -> dict:
    """The flyer velocity fitted to a CSV record of the probe's pressure (in GPa and us)."""
    fit = {"base": "model.yaml",
           "parameters": [{"field": "regions.flyer.velocity.0", "bounds": [350, 750]}],
           "reference": {"file": "record.csv", "time": {"name": "t_us", "units": "us"},
                         "value": {"name": "p_GPa", "units": "GPa"}},
           "objective": {"variable": "pressure", "probe": "inside"}}
    return merge(fit, changes)


def case_files(directory: Path) -> dict[Path, tuple[int, int]]:
    """Every finished case file of a fit directory, with its inode and modification time."""
    return {p: (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in sorted((directory / "cases").glob("*.nc"))}


@pytest.fixture(scope="module")
def factor_fit(tmp_path_factory):
    """(fit file, directory, CLI output) of coupling.factor fitted from [-1, 2] to
    reference runs at factors 0.3 and 0.7 (two fits sharing the grid), via the CLI."""
    directory = tmp_path_factory.mktemp("factor")
    fit = {"title": "disconnect factor from the back block's velocity", "base": "model.yaml",
           "parameters": [{"field": "coupling.factor", "bounds": [-1, 2]}],
           "reference": {"run": "reference.yaml",
                         "axes": [{"field": "coupling.factor", "values": [0.3, 0.7]}]},
           "objective": {"variable": "group_velocity", "group": "back"},
           "measures": [{"variable": "interface_gap"}]}
    path = write_fit(directory, fit, model=blocks_spec(0.0), reference=blocks_spec(0.3))
    out = directory / "out"
    result = CliRunner().invoke(app, ["fit", str(path), "-o", str(out), "--workers", "2", "-q"])
    assert result.exit_code == 0, result.output
    return path, out, result.output


@pytest.fixture(scope="module")
def two_fit(tmp_path_factory):
    """(directory, dataset) of the flyer velocity and c0 fitted together to a reference
    run at 500 m/s and 3940 m/s."""
    directory = tmp_path_factory.mktemp("two")
    fit = {"base": "model.yaml",
           "parameters": [{"field": "regions.flyer.velocity.0", "bounds": [350, 750]},
                          {"field": "materials.eos.cu.c0", "bounds": [3500, 4500]}],
           "reference": {"run": "reference.yaml"},
           "objective": {"variable": "pressure", "probe": "inside"},
           "search": {"grid": 3, "tolerance": 1.0e-2}}
    path = write_fit(directory, fit, model=probe_spec(600.0, 4200.0), reference=probe_spec())
    run_fit(load_fit(path), directory / "out", workers=2)
    return directory / "out", open_fit(directory / "out")


# --- recovering known parameters --------------------------------------------------


def test_recovers_a_known_disconnect_factor(factor_fit):
    _, out, output = factor_fit
    ds = open_fit(out)
    assert ds["optimum"].dims == ("factor", "parameter")
    for factor in (0.3, 0.7):
        fit = ds.sel(factor=factor)
        best = float(fit["optimum"].item())
        assert abs(best - factor) < 0.02, (factor, best)
        lo, hi = fit["bracket"].values[0]
        assert lo < best < hi and hi - lo < 0.02
        assert 0 < float(fit["uncertainty"].item()) < 0.01  # no noise: only the run's own error
        # the optimum is the best evaluation of this fit, and its series is the reference's
        assert float(fit["objective_at_optimum"]) == float(fit["objective"].min())
        np.testing.assert_allclose(fit["best_fit"], fit["reference"], rtol=0, atol=1.0)
        assert float(fit["best_final_interface_gap"]) == pytest.approx(
            float(fit["reference_final_interface_gap"]), rel=0.05)
    assert "coupling.factor=0.3: coupling.factor = 0.3" in output
    # the grid is one batch for both fits; every evaluation and reference is one case file
    assert int(ds["grid"].sum()) == 7 and (ds["status"] == "completed").all()
    keys = {*ds["case_key"].values, *ds["reference_case_key"].values.ravel()}
    assert {p.stem for p in case_files(out)} == keys


def test_fit_writes_its_dataset_and_report(factor_fit):
    _, out, _ = factor_fit
    ds = open_fit(out)
    assert ds.attrs["Conventions"].startswith("CF") and "lower bound" in ds.attrs["uncertainty"]
    assert ds["sample_time"].attrs["units"] == "s" and ds["reference"].attrs["units"] == "m s-1"
    assert ds["objective"].dims == ("factor", "evaluation") and ds["objective"].attrs["units"] == "1"
    assert list(ds["parameter"].values) == ["coupling.factor"]
    values = ds["value"].values[:, 0]
    assert (np.diff(values) > 0).all()  # evaluations by parameter value, each once
    report = (out / "report.md").read_text()
    assert "| factor=0.3 | 0.3" in report and "final_interface_gap" in report
    for name in ("objective_vs_parameter", "best_fit_vs_reference", "calibration"):
        assert (out / f"{name}.png").stat().st_size > 1000
        assert f"({name}.png)" in report


def test_recovers_two_parameters_at_once(two_fit):
    _, ds = two_fit
    velocity, c0 = ds["optimum"].values
    assert velocity == pytest.approx(500.0, rel=0.01) and c0 == pytest.approx(3940.0, rel=0.01)
    assert ds["uncertainty"].dims == ("parameter",) and np.isfinite(ds["uncertainty"]).all()
    assert int(ds["grid"].sum()) == 9 and int(ds["evaluations_requested"]) <= 100


def test_fits_a_noisy_csv_record(two_fit, tmp_path):
    """The reference run's probe pressure, resampled onto 70 other times, written in GPa
    against us and given a 2 % (of the peak) Gaussian noise of fixed seed. A least-squares
    fit then misses the velocity by about sigma / (sqrt(n) rms(dp/dv)); with p nearly
    proportional to v (dln p / dln v = 1 + s up / Us) that is 1.6 m/s. The fit must land
    within four of those, and report an uncertainty of that size."""
    out, ds = two_fit
    with xr.open_dataset(CaseStore(out).result_path(str(ds["reference_case_key"].values)),
                         group="probes/inside") as probe:
        t, p = probe["time"].values, probe["pressure"].values
    t_us = np.linspace(0.05, 1.15, 70)
    clean = np.interp(t_us * 1e-6, t, p) / 1e9
    sigma = 0.02 * clean.max()
    noisy = clean + np.random.default_rng(20261217).normal(0.0, sigma, len(t_us))
    np.savetxt(tmp_path / "record.csv", np.column_stack([t_us, noisy]), delimiter=",",
               header="t_us,p_GPa", comments="")
    path = write_fit(tmp_path, probe_fit(), model=probe_spec())
    outcome = run_fit(load_fit(path), tmp_path / "out", workers=2)
    up, us = 250.0, 3940.0 + 1.49 * 250.0
    expected = sigma / (np.sqrt(len(t_us)) * np.sqrt(np.mean((clean / 500.0) ** 2))
                        * (1 + 1.49 * up / us))
    (velocity,), (uncertainty,) = outcome.results[0].optimum, outcome.uncertainty[0]
    assert abs(velocity - 500.0) < 4 * expected, (velocity, expected)
    assert 0.5 < uncertainty / expected < 2, (uncertainty, expected)
    assert open_fit(tmp_path / "out")["reference"].attrs["units"] == "Pa"


# --- resuming -------------------------------------------------------------------------


def test_a_rerun_recomputes_nothing(factor_fit, tmp_path):
    path, out, _ = factor_fit
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    before = case_files(copy)
    outcome = run_fit(load_fit(path), copy, workers=2)
    assert outcome.ran == 0 and outcome.reused == len(before)
    assert case_files(copy) == before
    xr.testing.assert_equal(open_fit(copy), open_fit(out))


def test_a_fit_killed_after_the_grid_computes_only_the_rest(factor_fit, tmp_path):
    """A fit killed once its first batch finished left the grid and reference runs: the
    rerun computes the refinement alone, to the same result."""
    path, out, _ = factor_fit
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    ds = open_fit(out)
    first_batch = {*ds["case_key"].values[ds["grid"].values],
                   *ds["reference_case_key"].values.ravel()}
    store = CaseStore(copy)
    removed = [k for k in ds["case_key"].values if k not in first_batch]
    for key in removed:
        store.result_path(key).unlink()
    (copy / "fit.nc").unlink()
    kept = case_files(copy)
    assert len(kept) == len(first_batch) == 9 and removed
    outcome = run_fit(load_fit(path), copy, workers=2)
    assert outcome.ran == len(removed) and outcome.reused == len(first_batch)
    assert {p: s for p, s in case_files(copy).items() if p in kept} == kept
    xr.testing.assert_equal(open_fit(copy), ds)


# --- refusals -------------------------------------------------------------------------

RECORD = "t_us,p_GPa\n0.1,0.0\n0.5,1.0\n1.0,2.0\n"

#: name -> (fit changes, field path, reason); `record.csv`, `record.nc`, `model.yaml` and
#: `other.yaml` (a probe named `interface`) are beside the fit.
BAD = {
    "unknown field": ({"parameters": [{"field": "regions.flyer.velocty.0", "bounds": [350, 750]}]},
                      "parameters.0.field", "unknown field 'velocty'"),
    "empty bounds": ({"parameters": [{"field": "regions.flyer.velocity.0", "bounds": [500, 500]}]},
                     "parameters.0.bounds", "empty or reversed bounds"),
    "reversed bounds": ({"parameters": [{"field": "coupling.factor", "bounds": [2, -1]}]},
                        "parameters.0.bounds", "empty or reversed bounds"),
    "bound makes the base invalid": (
        {"parameters": [{"field": "materials.eos.cu.c0", "bounds": [-100, 4000]}]},
        "parameters.0.bounds", "c0 = -100 (lower bound) makes the base spec invalid: "
                               "materials.eos.cu.c0: Input should be greater than 0"),
    "a list, not a number": ({"parameters": [{"field": "regions.flyer.velocity", "bounds": [1, 2]}]},
                             "parameters.0.field", "fit one item: regions.flyer.velocity.0"),
    "missing CSV column": ({"reference": {"value": {"name": "p_Pa"}}},
                           "reference.value.name", "no column 'p_Pa'"),
    "missing netCDF variable": ({"reference": {"file": "record.nc", "value": {"name": "p_GPa"}}},
                                "reference.value.name", "no variable 'p_GPa'"),
    "units mismatch": ({"reference": {"value": {"units": "m"}}},
                       "reference.value.units", "units 'm' are [length], not pressure"),
    "probe not in the model": ({"objective": {"probe": "nowhere"}},
                               "objective.probe", "no probe 'nowhere' in the model spec"),
    "probe not in the reference": ({"reference": {"run": "other.yaml", "file": None, "time": None,
                                                  "value": None}},
                                   "objective.probe", "no probe 'inside' in the reference spec"),
    "variable the probe does not record": ({"objective": {"variable": "density"}},
                                           "objective.variable", "does not record 'density'"),
    "interface variable without groups": ({"objective": {"variable": "interface_gap",
                                                         "probe": None}},
                                          "objective.variable", "two or more groups"),
    "window past the run": ({"objective": {"window": [2.0e-7, 5.0e-6]}},
                            "objective.window", "after the model's control.max_time"),
    "reference axes on a file": ({"reference": {"axes": [{"field": "coupling.factor",
                                                          "values": [0.1]}]}},
                                 "reference.axes", "need a run reference"),
    "reference file a device": ({"reference": {"file": "/dev/zero"}},
                                "reference.file", "/dev/zero: is not a regular file"),
    "bounds wider than a float": (
        {"parameters": [{"field": "regions.flyer.velocity.0", "bounds": [-1e308, 1e308]}]},
        "parameters.0.bounds", "too far apart: their width is not a finite number"),
    "10^12 reference points": (
        {"reference": {"run": "other.yaml", "file": None, "time": None, "value": None,
                       "axes": [{"field": "regions.flyer.velocity.0",
                                 "linspace": {"start": 100, "stop": 200, "num": 10**12}}]}},
        "reference.axes", "the axes give 1.0e+12 cases, more than the limit of 1000000"),
}


def _without_nones(data):
    if isinstance(data, dict):
        return {k: _without_nones(v) for k, v in data.items() if v is not None}
    return data


@pytest.mark.parametrize("name", BAD)
def test_bad_fit_is_refused_before_anything_runs(tmp_path, cli, name):
    changes, where, reason = BAD[name]
    (tmp_path / "record.csv").write_text(RECORD)
    xr.Dataset({"pressure": ("t", [0.0, 1.0, 2.0], {"units": "GPa"})},
               coords={"t": ("t", [0.1, 0.5, 1.0], {"units": "us"})}).to_netcdf(tmp_path / "record.nc")
    other = probe_spec()
    other["output"]["probes"][0]["name"] = "interface"
    path = write_fit(tmp_path, _without_nones(probe_fit(**changes)), model=probe_spec(), other=other)
    with pytest.raises(SpecError) as info:
        load_fit(path)
    assert any(p == where and reason in r for p, r in info.value.problems), info.value.problems
    out = tmp_path / "out"
    result = cli("fit", path, "-o", out)
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert f"{path}: {where}: " in result.output and reason in result.output
    assert not out.exists()


def test_bounds_near_the_largest_float_have_a_finite_middle(tmp_path):
    """(lo + hi) / 2 overflows to inf here; lo + (hi - lo) / 2 does not."""
    path = write_fit(tmp_path, probe_fit(parameters=[{"field": "materials.eos.cu.c0",
                                                       "bounds": [1e308, 1.7e308]}]),
                     model=probe_spec())
    (tmp_path / "record.csv").write_text(RECORD)
    assert load_fit(path).parameters[0].width == pytest.approx(0.7e308)


def test_a_parameter_the_run_ignores_is_refused(tmp_path):
    base = probe_spec()
    base.update(groups={"a": ["flyer"], "b": ["target"]}, coupling={"mode": "welded"})
    path = write_fit(tmp_path, probe_fit(parameters=[{"field": "coupling.factor",
                                                       "bounds": [0, 1]}]), model=base)
    (tmp_path / "record.csv").write_text(RECORD)
    with pytest.raises(SpecError, match="parameters.0.field: coupling.factor does not change "
                                        "the run"):
        load_fit(path)


# --- units and reference files ------------------------------------------------------------


def test_units_are_read_with_cf_exponents():
    assert conversion_factor("cm s-1", "si", "velocity") == pytest.approx(0.01)
    assert conversion_factor("m/s", "cgs", "velocity") == pytest.approx(100.0)
    assert conversion_factor("g cm-3", "si", "density") == pytest.approx(1000.0)
    assert conversion_factor("us", "si", "time") == pytest.approx(1e-6)
    assert conversion_factor("GPa", "cgs", "pressure") == pytest.approx(1e10)
    assert conversion_factor("m s-1", "si", "velocity") == 1.0
    with pytest.raises(UnitsError, match="not velocity"):
        conversion_factor("m", "si", "velocity")
    with pytest.raises(UnitsError, match="cannot read units"):
        conversion_factor("bogus_unit", "si", "velocity")


def test_a_netcdf_reference_takes_its_units_attributes(tmp_path):
    xr.Dataset({"p": ("t", [0.0, 1.0, 2.0, 1.0], {"units": "GPa"})},
               coords={"t": ("t", [0.1, 0.4, 0.7, 1.0], {"units": "us"})}).to_netcdf(tmp_path / "r.nc")
    write_spec(tmp_path / "model.yaml", probe_spec())
    data = probe_fit()
    data["reference"] = {"file": "r.nc", "time": {"name": "t"}, "value": {"name": "p"}}
    fit = parse_fit(data, "fit.yaml", tmp_path)
    series = fit.points[0].series
    np.testing.assert_allclose(series.t, [1e-7, 4e-7, 7e-7, 1e-6])
    np.testing.assert_allclose(series.y, [0.0, 1e9, 2e9, 1e9])
    assert fit.window == pytest.approx((1e-7, 1e-6))


def test_grid_values_are_the_round_numbers_the_bounds_make():
    """u = 1/3 of [-1, 2] is factor 0 exactly (not -1.1e-16, which would be another run,
    with w just above 1), and u = 2/3 is factor 1."""
    p = FitParameter("coupling.factor", -1.0, 2.0)
    assert [p.value(k / 6) for k in range(7)] == [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]
    assert str(p.value(1 / 3)) == "0.0"  # not -0.0
    assert p.value(0.123456789) == pytest.approx(-1.0 + 3 * 0.123456789, abs=1e-11)


def test_a_fit_takes_a_better_point_another_fit_evaluated():
    """The optimum is the best evaluation of the session for that fit's misfit, and the
    bracket the nearest evaluations on either side, whoever asked for them."""
    evaluations = [Evaluation((x,), f"k{x}", "completed") for x in (0.0, 0.9, 1.0, 1.1, 2.0)]
    misfit = np.array([0.9, 0.05, 0.01, 0.2, 0.8])
    result = FitResult((0.9,), "converged", True, 5, [(0.0, 2.0)])
    _best_of_all(result, evaluations, misfit, 1)
    assert result.optimum == (1.0,) and result.bracket == [(0.9, 1.1)]
