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


FE = dict(rho0=7.85, c0=3.574e5, s=1.92, gamma0=1.8, gamma1=0.0, pmin=0.0)
G_FE, Y_FE = 8.18e11, 3.5e9


def _al(yield_stress=Y, shear_modulus=G):
    return material_row(**AL, shear_modulus=shear_modulus, yield_stress=yield_stress)


def _fe(yield_stress=Y_FE, shear_modulus=G_FE):
    return material_row(**FE, shear_modulus=shear_modulus, yield_stress=yield_stress)


def _assert_jumps(row, waves, velocity=0.0):
    """Each wave is a Rankine-Hugoniot jump (mass, momentum, energy) from the state ahead
    of it, starting from the body at rest at rho0 moving at ``velocity``."""
    ahead = exact.Wave(0.0, velocity, 0.0, row[0], 0.0)
    for w in waves:
        flux = ahead.rho * (w.speed - ahead.u)
        assert flux == pytest.approx(w.rho * (w.speed - w.u), rel=1e-9)
        assert w.stress - ahead.stress == pytest.approx(flux * (w.u - ahead.u), rel=1e-9)
        assert w.e - ahead.e == pytest.approx(
            0.5 * (w.stress + ahead.stress) * (1 / ahead.rho - 1 / w.rho), rel=1e-9)
        ahead = w


def _hugoniot(params):
    return exact.Hugoniot(params["rho0"], params["c0"], params["s"])


@pytest.mark.parametrize("flyer,target", [(AL, FE), (FE, AL), (AL, AL)])
def test_without_strength_the_jumps_are_the_impedance_match(flyer, target):
    """Without strength the general solution is one shock each side, the closed-form
    impedance match of docs/model.md section 10; for one material on itself u = V/2."""
    for v in (1.0e4, 1.0e5, 1.0e6):
        (tw,), (fw,) = exact.planar_impact(material_row(**flyer), material_row(**target), v)
        match = exact.impedance_match(_hugoniot(flyer), _hugoniot(target), v)
        assert tw.u == pytest.approx(match.u, rel=1e-9) and fw.u == pytest.approx(match.u, rel=1e-9)
        for w in (tw, fw):
            assert w.stress == pytest.approx(match.pressure, rel=1e-9)
        assert tw.speed == pytest.approx(match.shock_speed_target, rel=1e-9)
        assert v - fw.speed == pytest.approx(match.shock_speed_flyer, rel=1e-9)
        assert tw.e == pytest.approx(0.5 * match.u**2, rel=1e-9)  # e = u^2/2 behind a shock
        assert fw.e == pytest.approx(0.5 * (v - match.u) ** 2, rel=1e-9)
        if flyer is target:
            assert match.u == pytest.approx(v / 2, rel=1e-12)


def test_aluminium_onto_armco_iron_with_strength():
    """Al 6061-T6 at 1 km/s onto Armco iron, both elastic-perfectly-plastic: an elastic
    precursor and a plastic shock on each side, and the state behind them."""
    target, flyer = exact.planar_impact(_al(), _fe(), 1.0e5)
    assert len(target) == len(flyer) == 2
    assert target[-1].u / 1.0e5 == pytest.approx(0.3346, rel=2e-4)  # km/s
    assert target[-1].stress / 1.0e10 == pytest.approx(11.195, rel=5e-4)  # GPa


CASES = {  # flyer row, target row, impact speed; the number of waves into target, flyer
    "al_fe": (_al(), _fe(), 1.0e5, 2, 2),
    "fe_al": (_fe(), _al(), 1.0e5, 2, 2),
    "al_al": (_al(), _al(), 1.0e5, 2, 2),
    "al_fe_flyer_overdriven": (_al(), _fe(), 2.0e5, 2, 1),
    "al_al_overdriven": (_al(), _al(), 1.0e6, 1, 1),
    "al_fe_strength_in_flyer": (_al(), material_row(**FE), 1.0e5, 1, 2),
    "al_fe_strength_in_target": (material_row(**AL), _fe(), 1.0e5, 2, 1),
    "elastic": (_al(np.inf), _al(np.inf), 2.0e3, 1, 1),
}


@pytest.mark.parametrize("case", CASES)
def test_the_waves_are_jumps_and_the_interface_is_continuous(case):
    frow, trow, v, ntarget, nflyer = CASES[case]
    target, flyer = exact.planar_impact(frow, trow, v)
    assert (len(target), len(flyer)) == (ntarget, nflyer)
    _assert_jumps(trow, target)
    _assert_jumps(frow, flyer, v)
    assert flyer[-1].u == pytest.approx(target[-1].u, rel=1e-12)
    assert flyer[-1].stress == pytest.approx(target[-1].stress, rel=1e-9)
    assert 0.0 < target[-1].u < v
    # fastest first, each wave ahead of the interface
    assert all(a.speed > b.speed for a, b in zip(target, target[1:]))
    assert all(a.speed < b.speed for a, b in zip(flyer, flyer[1:]))
    assert target[-1].speed > target[-1].u and flyer[-1].speed < flyer[-1].u


def test_strength_on_one_side_only():
    """The side without strength carries the hydrodynamic shock of its Hugoniot; the side
    with strength its elastic precursor and plastic shock."""
    for frow, trow, fluid in ((_al(), material_row(**FE), "target"),
                              (material_row(**AL), _fe(), "flyer")):
        target, flyer = exact.planar_impact(frow, trow, 1.0e5)
        u = target[-1].u
        if fluid == "target":
            (shock,), up, params = target, u, FE
        else:
            (shock,), up, params = flyer, 1.0e5 - u, AL
        assert shock.stress == pytest.approx(_hugoniot(params).pressure(up), rel=1e-9)
        strong = flyer if fluid == "target" else target
        assert len(strong) == 2 and strong[0].stress < strong[1].stress


def test_swapping_flyer_and_target_mirrors_the_solution():
    """Fe onto Al at V is Al onto Fe at V seen from the flyer: each side's waves are the
    other solution's waves into the same material, mirrored."""
    v = 1.0e5
    target, flyer = exact.planar_impact(_al(), _fe(), v)
    swapped_target, swapped_flyer = exact.planar_impact(_fe(), _al(), v)
    for a, b in ((target, exact.mirror(swapped_flyer, v)), (flyer, exact.mirror(swapped_target, v))):
        assert len(a) == len(b) == 2
        for wa, wb in zip(a, b):
            for field in ("speed", "u", "stress", "rho", "e"):
                assert getattr(wa, field) == pytest.approx(getattr(wb, field), rel=1e-9)


def test_elastic_precursor_tends_to_the_linear_theory():
    """On each side the exact precursor differs from c_L and sigma_HEL of docs/model.md
    section 10 by O(Y / 2G) and tends to them as Y -> 0, at the yield density."""
    for scale in (1.0, 0.1, 0.01):
        target, flyer = exact.planar_impact(_al(scale * Y), _fe(scale * Y_FE), 1.0e5)
        for params, g, y, precursor in ((FE, G_FE, scale * Y_FE, target[0]),
                                        (AL, G, scale * Y, exact.mirror(flyer, 1.0e5)[0])):
            hel = exact.hugoniot_elastic_limit(params["rho0"], params["c0"], g, y)
            c_l = exact.longitudinal_speed(params["rho0"], params["c0"], g)
            assert abs(precursor.stress / hel - 1) < 2.5 * y / (2 * g)
            assert abs(precursor.speed / c_l - 1) < 1.5 * y / (2 * g)
            assert precursor.rho == pytest.approx(params["rho0"] * np.exp(y / (2 * g)), rel=1e-12)


def test_overdriven_plastic_shock_is_one_wave():
    """Al onto Al: the plastic shock reaches the precursor's speed (6.449 km/s) at
    V = 1.669 km/s; just below there are two waves each side, just above one, whose speed
    is then just above the precursor's."""
    (precursor, plastic), _ = exact.planar_impact(_al(), _al(), 1.65e5)
    assert plastic.speed == pytest.approx(precursor.speed, rel=0.01)
    assert plastic.speed < precursor.speed
    target, flyer = exact.planar_impact(_al(), _al(), 1.69e5)
    assert len(target) == len(flyer) == 1
    assert precursor.speed < target[0].speed < 1.01 * precursor.speed
    assert [len(w) for w in exact.planar_impact(_al(), _al(), 1.0e6)] == [1, 1]  # 10 km/s


def test_below_yield_one_elastic_wave():
    row = material_row(**{**AL, "s": 0.0, "gamma0": 0.0}, shear_modulus=G, yield_stress=np.inf)
    (wave,), _ = exact.planar_impact(row, row, 2.0e3)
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
    waves, flyer_waves = exact.planar_impact(row, row, velocity)
    u, stress = exact.planar_fields(s.x[:, 0], s.t, velocity, waves, flyer_waves)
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
                                  pytest.param("planar_al_fe_strength.yaml", marks=pytest.mark.slow),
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


def test_verification_with_strength_takes_any_pair_of_materials():
    """Different materials, with strength on one side only, have an exact reference."""
    spec = sphstudy.load_spec(STUDIES / "planar_al_fe.yaml").model_dump(by_alias=True)
    spec = put(spec, "materials.strength", {"fe": {"model": "elastic_perfectly_plastic",
                                                   "shear_modulus": G_FE, "yield": Y_FE}})
    spec = sphstudy.parse_spec(put(spec, "regions.target.strength", "fe"))
    assert spec.regions["target"].strength == "fe" and spec.regions["flyer"].strength is None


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
