"""Exact planar-impact references, the error measures of a verified run, the convergence
fits and the verification studies' report (sphstudy.verify: exact, measures, convergence)."""

import copy
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

import sphstudy
from solver.materials import material_row
from sphstudy.verify import exact, measures as verification
from sphstudy.study.collect import open_study
from sphstudy.verify.convergence import convergence_lines, convergence_table, fit_power
from sphstudy.spec.errors import SpecError
from sphstudy.runner.scene import build_scene
from sphstudy.study import parse_study
from tiny_specs import put

STUDIES = Path(__file__).resolve().parents[1] / "studies"
AL = dict(rho0=2.703, c0=5.24e5, s=1.4, gamma0=1.97, gamma1=0.0, pmin=0.0)
G, Y = 2.76e11, 2.9e9


def test_symmetric_jumps_reproduce_the_impedance_match():
    """Without strength the general jump solver and the closed-form match agree."""
    row = material_row(**AL)
    for v in (1.0e4, 1.0e5, 1.0e6):
        (jump,) = exact.symmetric_impact(row, v)
        (match,), _ = exact.hydro_impact(row, row, v)
        assert jump.u == pytest.approx(v / 2, rel=1e-9)
        assert jump.stress == pytest.approx(match.stress, rel=1e-6)
        assert jump.speed == pytest.approx(match.speed, rel=1e-6)
        assert jump.e == pytest.approx(0.5 * (v / 2) ** 2, rel=1e-6)  # e = u^2/2 behind a shock


def test_elastic_precursor_tends_to_the_linear_theory():
    """The exact precursor differs from c_L and sigma_HEL of docs/model.md section 10 by
    O(Y / 2G) and tends to them as Y -> 0; each jump conserves mass, momentum, energy."""
    c_l = exact.longitudinal_speed(AL["rho0"], AL["c0"], G)
    for y in (2.9e9, 2.9e8, 2.9e7):
        row = material_row(**AL, shear_modulus=G, yield_stress=y)
        precursor, plastic = exact.symmetric_impact(row, 1.0e5)
        hel = exact.hugoniot_elastic_limit(AL["rho0"], AL["c0"], G, y)
        assert abs(precursor.stress / hel - 1) < 2.5 * y / (2 * G)
        assert abs(precursor.speed / c_l - 1) < 1.5 * y / (2 * G)
        assert plastic.u == pytest.approx(5.0e4, rel=1e-9) and plastic.speed < precursor.speed
        for ahead, w in ((exact.Wave(0, 0, 0, AL["rho0"], 0), precursor), (precursor, plastic)):
            flux = ahead.rho * (w.speed - ahead.u)
            assert flux == pytest.approx(w.rho * (w.speed - w.u), rel=1e-9)
            assert w.stress - ahead.stress == pytest.approx(flux * (w.u - ahead.u), rel=1e-9)
            assert w.e - ahead.e == pytest.approx(
                0.5 * (w.stress + ahead.stress) * (1 / ahead.rho - 1 / w.rho), rel=1e-9)


def test_below_yield_one_elastic_wave():
    row = material_row(**{**AL, "s": 0.0, "gamma0": 0.0}, shear_modulus=G, yield_stress=np.inf)
    (wave,) = exact.symmetric_impact(row, 2.0e3)
    assert wave.speed == pytest.approx(exact.longitudinal_speed(AL["rho0"], AL["c0"], G), rel=1e-3)
    assert wave.stress == pytest.approx(AL["rho0"] * wave.speed * 1.0e3, rel=1e-6)


def test_error_measures_vanish_on_the_exact_profile():
    """A state set to the exact profile at the run's end has no error (but the particles
    sitting on a front), and the plateau errors are exactly zero."""
    spec = sphstudy.load_spec(STUDIES / "planar_al_al_strength.yaml")
    scene = build_scene(spec)
    s = scene.state
    s.t = spec.control.max_time
    velocity = spec.regions["flyer"].velocity[0]
    row = scene.table[1]
    waves = exact.symmetric_impact(row, velocity)
    u, stress = exact.planar_fields(s.x[:, 0], s.t, velocity, waves, exact.mirror(waves, velocity))
    s.v[:, 0] = u
    s.p[:] = stress + 2.0 * row[7] / 3.0 * (stress > waves[0].stress * 1.0001)
    s.S[:, 0, 0] = s.p - stress
    errors = verification.errors(spec, scene, s)
    assert errors["error_plateau"] == 0.0
    assert errors["error_l1"] < 3 * scene.spacing / 5.5  # at most a few front particles
    s.v[:, 0] *= 1.01
    assert verification.errors(spec, scene, s)["error_l1"] > 0.004


@pytest.mark.parametrize("name", ["planar_al_al.yaml", "planar_al_fe.yaml",
                                  pytest.param("planar_al_al_strength.yaml", marks=pytest.mark.slow),
                                  "planar_elastic.yaml"])
def test_shipped_planar_runs_meet_their_exact_reference(name):
    a = sphstudy.run(sphstudy.load_spec(STUDIES / name)).attrs
    assert a["classification"] == "stable"
    assert a["error_l1"] < 0.015
    assert a["error_plateau"] < 0.02


def test_verification_spec_is_checked():
    spec = sphstudy.load_spec(STUDIES / "planar_al_al.yaml").model_dump(by_alias=True)
    for path, value, message in [
        ("verification.flyer", "nope", "unknown region 'nope'"),
        ("regions.target.velocity", [1.0], "the target must be at rest"),
        ("regions.target.shape.lower", [0.1], "they must touch"),
        ("regions.target.density", 3.0, "must start at its eos's solid density"),
    ]:
        with pytest.raises(SpecError, match=message):
            sphstudy.parse_spec(put(copy.deepcopy(spec), path, value))


def test_fit_power_recovers_order_and_skips_bad_points():
    x = np.array([0.1, 0.05, 0.025, 0.0125])
    slope, intercept = fit_power(x, 3.0 * x**1.7)
    assert slope == pytest.approx(1.7) and np.exp(intercept) == pytest.approx(3.0)
    assert fit_power(x, np.array([np.nan, 0.0, 2.0, 1.0]))[0] == pytest.approx(1.0)
    assert np.isnan(fit_power(x, np.array([np.nan, 0.0, -1.0, 1.0]))[0])


def _synthetic(order):
    spacing = np.array([0.04, 0.02, 0.01])
    kernels = ["a", "b"]
    err = np.array([[0.5 * s**p for s in spacing] for p in order])
    wall = np.array([[1e-3 / s**2 for s in spacing]] * 2)
    return xr.Dataset({"status": (("kernel", "spacing"), np.full((2, 3), "completed")),
                       "error_l1": (("kernel", "spacing"), err),
                       "wall_time": (("kernel", "spacing"), wall)},
                      coords={"kernel": kernels, "spacing": spacing})


def test_convergence_lines_fit_order_and_cost():
    lines = convergence_lines(_synthetic([1.0, 2.0]))
    assert [line.label for line in lines] == ["kernel=a", "kernel=b"]
    for line, p in zip(lines, (1.0, 2.0)):
        assert line.order["error_l1"] == pytest.approx(p)
        assert line.cost["error_l1"] == pytest.approx(p / 2)  # wall ~ spacing^-2
        expected = 0.5 * (1e-3) ** (p / 2)  # error at 1 s of wall time
        assert line.at_one_second["error_l1"] == pytest.approx(expected)
    assert convergence_table(_synthetic([1.0, 2.0])).row_count == 2
    assert convergence_lines(_synthetic([1.0, 2.0]).drop_vars("error_l1")) == []


def test_verification_study_report_from_the_dataset_alone(tmp_path, cli):
    """A small verification study (two named cases, three resolutions) runs, collects its
    errors, and `sphstudy report` prints the orders and draws error against time."""
    study = {"title": "tiny verification",
             "cases": [{"name": "hydro", "base": str(STUDIES / "planar_al_al.yaml"),
                        "set": {"control.max_time": 1.0e-6}},
                       {"name": "elastic", "base": str(STUDIES / "planar_elastic.yaml"),
                        "set": {"control.max_time": 1.0e-6}}],
             "axes": [{"field": "particles.spacing", "values": [0.04, 0.02, 0.01]}]}
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(study), encoding="utf-8")
    out = tmp_path / "out"
    result = cli("study", str(path), "-o", str(out), "--workers", "1", "-q")
    assert result.exit_code == 0, result.output
    ds = open_study(out)
    assert ds["error_l1"].dims == ("case", "spacing")
    assert np.all(np.isfinite(ds["error_l1"].values))
    assert list(ds["classification"].values.ravel()) == ["stable"] * 6
    for line in convergence_lines(ds):
        assert line.order["error_l1"] > 0.3  # the profile error falls with resolution
    result = cli("report", str(out))
    assert result.exit_code == 0, result.output
    assert "error against resolution and run time" in result.output
    assert (out / "error_vs_time.png").stat().st_size > 10_000
    assert (out / "stability_map.png").is_file()


def test_named_cases_expand_in_front_of_the_axes(tmp_path):
    base = str(STUDIES / "planar_al_al.yaml")
    study = parse_study({"cases": [{"name": "a", "base": base},
                                   {"name": "b", "base": base, "set": {"kernel": "wendland_c2"}}],
                         "axes": [{"field": "particles.spacing", "values": [0.02, 0.01]}]})
    assert [d.name for d in study.dims] == ["case", "spacing"]
    assert [(c.values["case"], c.spec.kernel) for c in study.cases] == [
        ("a", "cubic_spline"), ("a", "cubic_spline"), ("b", "wendland_c2"), ("b", "wendland_c2")]
    for bad, message in [
        ({"cases": [{"name": "a", "base": base, "set": {"nope.x": 1}}]}, "cases.0.set: nope.x"),
        ({"cases": [{"name": "a"}]}, "cases.0.base: needs a base"),
        ({"cases": [{"name": "a", "base": base}, {"name": "a", "base": base}]}, "is also cases.0"),
        ({"base": base}, "axes: give axes, cases or both"),
    ]:
        with pytest.raises(SpecError, match=message):
            parse_study(bad, "s.yaml")
