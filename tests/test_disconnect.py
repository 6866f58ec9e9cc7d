"""Groups and disconnects (docs/model.md section 5): the pair weight, its effect on the force
across an interface, conservation for every factor, and f = 0 reproducing a welded run."""

import copy
from pathlib import Path

import numpy as np
import pytest

import sphstudy
from solver.coupling import NORMAL_STRESS, PRESSURE, SEPARATION, TENSION, in_tension, pair_weight
from solver.simulation import Simulation
from sphstudy.runner.scene import build_scene
from tiny_specs import tiny_spec

STUDIES = Path(__file__).resolve().parents[1] / "studies"
FACTORS = [-1.0, 0.0, 0.5, 1.0, 2.0]


def _coupling(f):
    return {"mode": "welded"} if f is None else {"mode": "partial", "factor": f}


def _frozen_force(f, density_ratio):
    """Total force on the flyer block for one frozen state (uniform density, at rest)."""
    spec = sphstudy.parse_spec(tiny_spec(coupling=_coupling(f),
                                         regions={"flyer": {"velocity": [0.0, 0.0]}}))
    scene = build_scene(spec)
    s = scene.state
    s.rho[:] = density_ratio * s.rho
    sim = Simulation(s, scene.table, scene.numerics, scene.coupling)
    sim.evaluate()
    flyer = s.mat == 0
    terms = s.m[flyer, None] * s.dv[flyer]
    return terms.sum(axis=0), np.abs(terms).sum(axis=0), s


@pytest.mark.parametrize("f", FACTORS)
def test_interface_force_in_tension_scales_with_one_minus_f(f):
    welded, scale, s = _frozen_force(None, 0.995)
    assert np.all(s.p < 0)  # the whole state is in tension
    force, _, s = _frozen_force(f, 0.995)
    assert abs(welded[0]) > 1e-3 * scale[0]  # a real force pulls the blocks together
    np.testing.assert_allclose(force, (1.0 - f) * welded, rtol=0, atol=1e-12 * scale.max())
    cross = s.stats[s.mat == 0, 1, :].sum(axis=0)
    assert cross[0] > 0 and cross[1] == cross[0]  # every interface pair is in tension
    assert cross[2] == (cross[0] if f == 1.0 else 0)  # cut
    assert cross[3] == (cross[0] if f not in (0.0, 1.0) else 0)  # partially coupled


@pytest.mark.parametrize("f", FACTORS)
def test_interface_force_in_compression_ignores_the_factor(f):
    welded, _, _ = _frozen_force(None, 1.005)
    force, _, s = _frozen_force(f, 1.005)
    assert np.all(s.p > 0)
    np.testing.assert_array_equal(force, welded)
    assert s.stats[:, :, 1:].sum() == 0  # nothing in tension, cut or partial


def test_pair_weight_and_tension_are_symmetric():
    rng = np.random.default_rng(3)
    n = 40
    sig = rng.normal(size=(n, 2, 2))
    sig = 0.5 * (sig + np.swapaxes(sig, 1, 2))
    rho = rng.uniform(1.0, 3.0, n)
    p = rng.normal(size=n)
    factors = rng.normal(size=(3, 3))
    factors = factors + factors.T
    for _ in range(300):
        i, j = rng.choice(n, 2, replace=False)
        nx, ny = rng.normal(size=2)
        norm = np.hypot(nx, ny)
        nx, ny = nx / norm, ny / norm
        vdotx = rng.normal()
        gi, gj = rng.integers(-1, 3, 2)
        for criterion in (NORMAL_STRESS, PRESSURE, SEPARATION):
            for stress in (sig, None):  # a solid; a fluid (no deviator)
                t_ij = in_tension(criterion, i, j, nx, ny, 0.0, vdotx, stress, rho, p, 2)
                t_ji = in_tension(criterion, j, i, -nx, -ny, 0.0, vdotx, stress, rho, p, 2)
                assert t_ij == t_ji
                for failed in (False, True):
                    assert pair_weight(t_ij, gi, gj, factors, True, failed) == pair_weight(
                        t_ji, gj, gi, factors, True, failed)


def _pulled_apart(f):
    """The two blocks pulled apart at 2 x 50 m/s; history of the interface."""
    spec = sphstudy.parse_spec(tiny_spec(
        coupling=_coupling(f),
        regions={"flyer": {"velocity": [-5.0e3, 0.0]}, "target": {"velocity": [5.0e3, 0.0]}},
        control={"max_time": 4.0e-6}, output={"restart": {"interval": None}}))
    return sphstudy.run(spec)["history"].ds


def test_pulled_apart_welded_holds_disconnected_separates_partial_between():
    runs = {f: _pulled_apart(f) for f in (None, 0.5, 1.0)}
    sep = {f: float(h.com_separation.values[-1, 0]) for f, h in runs.items()}
    gap = {f: float(h.interface_gap.values[-1, 0]) for f, h in runs.items()}
    spacing = 0.05
    assert abs(gap[None]) < 0.1 * spacing  # welded: the interface holds (the bodies stretch)
    assert gap[None] < gap[0.5] < gap[1.0]
    # disconnected: flies apart at the full 100 m/s, no tension carried across
    assert sep[1.0] == pytest.approx(1.0e4 * 4.0e-6, rel=0.05)
    assert sep[None] < sep[0.5] < sep[1.0]
    mom = {f: h.region_momentum.values[:, 0, 0] for f, h in runs.items()}
    change = {f: np.abs(m - m[0]).max() for f, m in mom.items()}
    assert change[1.0] < 1e-3 * change[None]
    coupled = {f: float(h.interface_coupled_fraction.values[-1, 0]) for f, h in runs.items()}
    assert coupled[1.0] < 0.2 < coupled[0.5] < coupled[None]


def _seed(name, **update):
    spec = sphstudy.load_spec(STUDIES / name)
    out = spec.output.model_copy(update={"restart": spec.output.restart.model_copy(
        update={"interval": None})})
    return spec.model_copy(update={"output": out, **update})


def _with(spec, control=None, coupling=None, gradient_correction=False):
    update = {"gradient_correction": gradient_correction}
    if control:
        update["control"] = spec.control.model_copy(update=control)
    if coupling is not None:
        update["coupling"] = sphstudy.parse_spec(
            {**spec.model_dump(by_alias=True), "coupling": coupling}).coupling
    return spec.model_copy(update=update)


@pytest.mark.slow
def test_factor_zero_is_bit_identical_to_welded_on_the_seed_scene():
    # every spelling of factor 0 is the all-ones table (tests/test_coupling.py), which the
    # pair loop skips; here the loop applies it anyway: w = 1 must change nothing
    scene = build_scene(_seed("seed_scene.yaml"))
    assert not scene.coupling.objects
    sims = [Simulation(copy.deepcopy(scene.state), scene.table, copy.deepcopy(scene.numerics),
                       coupling) for coupling in (scene.coupling,
                                                   scene.coupling._replace(objects=True))]
    for sim in sims:
        sim.initialise()
        for _ in range(1200):  # about 22 us: past the impact, the interface in tension
            sim.step()
    a, b = (sim.state for sim in sims)
    assert a.t > 2.0e-5 and a.stats[:, :, TENSION].sum() > 0  # weighted pairs there were
    for name in ("x", "v", "rho", "e", "h", "S", "stats"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("f, correction", [
    *(pytest.param(f, False, marks=pytest.mark.slow) for f in (-1.0, 0.0, 1.0, 2.0, 5.0)),
    (0.5, False), (0.5, True), pytest.param(5.0, True, marks=pytest.mark.slow)])
def test_seed_scene_conserves_for_every_factor(f, correction):
    """At every factor; with the gradient correction (whose pair gradient is antisymmetric)
    at the report's 0.5 and at the largest, 5."""
    spec = _with(_seed("seed_partial.yaml"), control={"max_time": 2.0e-5},
                 coupling={"mode": "partial", "factor": f}, gradient_correction=correction)
    tree = sphstudy.run(spec)
    h = tree["history"].ds
    p = h.total_momentum.values
    assert np.abs(p - p[0]).max() <= 1e-12 * np.linalg.norm(p[0])
    e = h.total_energy.values
    assert np.abs(e - e[0]).max() <= 1e-3 * e[0]
    assert tree.attrs["status"] == "completed", tree.attrs["reason"]


def _failure_state(disconnect_damage, density_ratio, failed_flyer=False):
    spec = sphstudy.parse_spec(tiny_spec(
        coupling={"mode": "welded", "failure": "pmin", "disconnect_damage": disconnect_damage},
        regions={"flyer": {"velocity": [0.0, 0.0]}},
        output={"snapshots": {"variables": ["damage", "pressure"]}}))
    scene = build_scene(spec)
    s = scene.state
    s.rho[:] = density_ratio * s.rho
    if failed_flyer:
        s.damage[s.mat == 0] = 1.0
    sim = Simulation(s, scene.table, scene.numerics, scene.coupling)
    sim.evaluate()
    return s, scene


def test_pmin_failure_marks_damage_and_removes_tension_and_deviator():
    s, scene = _failure_state(False, 0.98)  # eta = -0.02: P = -1.5e10 < pmin = -6e9
    assert np.all(s.damage == 1.0)
    assert np.all(s.p == 0.0)
    s.S[:] = 1.0e9
    from solver import strength
    strength.radial_return(s.S, s.mat, scene.table, s.damage, s.eps_p)
    assert not s.S.any()
    s, _ = _failure_state(False, 0.995)  # P = -3.7e9 > pmin: no failure
    assert not s.damage.any() and np.all(s.p < 0)


@pytest.mark.slow
def test_damage_disconnects_cut_tension_pairs_with_a_failed_particle():
    """Failed flyer (P clipped to 0) against an intact target in tension: the pairs across
    are in tension (normal stress > 0), so with damage disconnects they carry nothing."""
    on, _ = _failure_state(True, 0.995, failed_flyer=True)
    off, _ = _failure_state(False, 0.995, failed_flyer=True)
    flyer = on.mat == 0
    force_on = (on.m[flyer, None] * on.dv[flyer]).sum(axis=0)
    force_off = (off.m[flyer, None] * off.dv[flyer]).sum(axis=0)
    scale = np.abs(off.m[flyer, None] * off.dv[flyer]).sum()
    assert abs(force_off[0]) > 1e-3 * scale  # without damage disconnects the target pulls
    assert abs(force_on[0]) < 1e-12 * scale  # with them nothing crosses
    assert on.stats[flyer, 1, 2].sum() == on.stats[flyer, 1, 0].sum() > 0  # all cut


@pytest.mark.slow
@pytest.mark.parametrize("correction", [False, True])
def test_seed_three_calculations_to_200_us(correction):
    """The report's three runs to its 200 us, at 800 particles to keep the suite short (the
    deck's 3000-particle figures are in the README): welded holds, disconnected lifts off,
    0.5 lies in between; with and without the gradient correction."""
    result = {}
    for name in ("seed_scene.yaml", "seed_partial.yaml", "seed_disconnected.yaml"):
        data = _seed(name).model_dump(by_alias=True)
        data["particles"] = {"nparticles": 800}
        data["gradient_correction"] = correction
        data["output"] = {"history": {"interval": 1.0e-6}}
        tree = sphstudy.run(sphstudy.parse_spec(data))
        assert tree.attrs["status"] == "completed" and tree.attrs["end_time"] == 2.0e-4
        h = tree["history"].ds
        result[name] = (h.interface_gap.values[-1, 0] / tree.attrs["spacing"],
                        h.interface_coupled_fraction.values[-1, 0])
    (g_w, c_w), (g_p, c_p), (g_d, c_d) = result.values()
    # gaps in lattice spacings: welded stays shut, disconnected opens far more than 0.5
    assert abs(g_w) < 0.05 and g_w < g_p < g_d and g_d > 5.0 * g_p
    assert c_d < 0.5 < c_p < c_w + 0.05


@pytest.mark.parametrize("criterion, opening, scaled", [
    ("pressure", 0.0, True), ("separation", 0.0, False), ("separation", 1.0e3, True)])
def test_tension_criteria(criterion, opening, scaled):
    """``pressure`` sees the uniform tension; ``separation`` only pairs that open."""
    def force(coupling):
        spec = sphstudy.parse_spec(tiny_spec(
            coupling={**coupling, "tension": criterion},
            regions={"flyer": {"velocity": [-opening, 0.0]}, "target": {"velocity": [0.0, 0.0]}}))
        scene = build_scene(spec)
        s = scene.state
        s.rho[:] = 0.995 * s.rho
        Simulation(s, scene.table, scene.numerics, scene.coupling).evaluate()
        return (s.m[s.mat == 0, None] * s.dv[s.mat == 0]).sum(axis=0)

    welded = force({"mode": "welded"})
    half = force({"mode": "partial", "factor": 0.5})
    if scaled:
        np.testing.assert_allclose(half[0], 0.5 * welded[0], rtol=1e-9)
    else:
        assert np.array_equal(half, welded)


#: The 3D seed scene in tests: 5600 particles (spacing 0.15 cm; the rod keeps 10).
SPACING_3D = 0.15


def _seed_3d(name, max_time, **update):
    data = _seed(name).model_dump(by_alias=True)
    data["particles"] = {"spacing": SPACING_3D}
    data["control"]["max_time"] = max_time
    data["output"] = {"history": {"interval": 1.0e-6}}
    return sphstudy.parse_spec({**data, **update})


@pytest.mark.parametrize("f", [*(pytest.param(f, marks=pytest.mark.slow) for f in (-1.0, 1.0, 2.0, 5.0)), 0.5])
def test_3d_seed_scene_conserves_for_every_factor(f):
    """The 3D seed scene over 20 us (the rod strikes at 7 us): momentum to 1e-12 and
    energy to 1e-3 at every factor (factor 0, the welded run, in the next test)."""
    spec = _seed_3d("seed_partial_3d.yaml", 2.0e-5, coupling={"mode": "partial", "factor": f})
    tree = sphstudy.run(spec)
    assert tree.attrs["status"] == "completed", tree.attrs["reason"]
    h = tree["history"].ds
    p = h.total_momentum.values
    assert np.abs(p - p[0]).max() <= 1e-12 * np.linalg.norm(p[0])
    e = h.total_energy.values
    assert np.abs(e - e[0]).max() <= 1e-3 * e[0]


@pytest.mark.slow
@pytest.mark.long
def test_3d_seed_three_calculations_keep_the_2d_order():
    """The 3D seed scene's three runs to the report's 200 us at the tests' 0.15 cm keep
    the 2D order (4.5 minutes on 2 cores, so in the long tier)."""
    _assert_the_2d_order([_seed_3d(name, 2.0e-4) for name in (
        "seed_scene_3d.yaml", "seed_partial_3d.yaml", "seed_disconnected_3d.yaml")])


def _assert_the_2d_order(specs):
    """Run the welded, partial and disconnected `specs`: at their end welded gap < partial
    gap < disconnected gap, the disconnected gap a tenth of a spacing or more, and only
    the disconnected groups' centres of mass drawn apart."""
    gap, separation = [], []
    for spec in specs:
        tree = sphstudy.run(spec)
        assert tree.attrs["status"] == "completed", tree.attrs["reason"]
        h = tree["history"].ds
        gap.append(h.interface_gap.values[-1, 0] / tree.attrs["spacing"])
        separation.append(h.com_separation.values[-1, 0])
    welded, partial, disconnected = gap
    assert welded < partial < disconnected and disconnected > 0.1
    assert separation[2] > max(separation[:2])


@pytest.mark.slow
@pytest.mark.long
def test_axisymmetric_seed_three_calculations_keep_the_2d_order():
    """The seed target struck along its axis (seed_scene_rz.yaml), welded, partial (0.5)
    and disconnected, to 200 us, keeps the 2D order (about 2.5 minutes a run on 2 cores,
    so in the long tier)."""
    base = sphstudy.load_spec(STUDIES / "seed_scene_rz.yaml").model_dump(by_alias=True)
    base["output"] = {"history": {"interval": 1.0e-6}}
    _assert_the_2d_order([sphstudy.parse_spec({**base, "coupling": coupling}) for coupling in (
        {"mode": "welded"}, {"mode": "partial", "factor": 0.5}, {"mode": "disconnected"})])


def _totals(s):
    """Total momentum and total energy of a state."""
    return s.m @ s.v, s.m @ (0.5 * (s.v * s.v).sum(axis=1) + s.e)


@pytest.mark.slow
def test_3d_factor_zero_is_bit_identical_to_welded_and_conserves():
    """As in 2D: w = 1 applied by the pair loop to every pair changes nothing, in 3D. The
    welded run (factor 0's, whose all-ones table the pair loop skips) conserves as
    test_3d_seed_scene_conserves_for_every_factor asks of every factor, at every step."""
    scene = build_scene(_seed_3d("seed_scene_3d.yaml", 2.0e-5))
    sims = [Simulation(copy.deepcopy(scene.state), scene.table, copy.deepcopy(scene.numerics),
                       coupling) for coupling in (scene.coupling,
                                                   scene.coupling._replace(objects=True))]
    p0, e0 = _totals(scene.state)
    for k, sim in enumerate(sims):
        sim.initialise()
        while sim.state.t < 2.0e-5:
            sim.step(2.0e-5)
            assert sim.status is None, sim.status
            if k == 0:
                p, e = _totals(sim.state)
                assert np.abs(p - p0).max() <= 1e-12 * np.linalg.norm(p0)
                assert abs(e - e0) <= 1e-3 * e0
    a, b = (sim.state for sim in sims)
    assert a.stats[:, :, TENSION].sum() > 0  # weighted pairs there were
    for name in ("x", "v", "rho", "e", "h", "S", "stats"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
