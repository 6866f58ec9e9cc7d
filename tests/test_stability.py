"""Artificial stress, the stability checks and the classification (sphstudy/stability.py).

Every failure mode ends in a recorded classification with the step and time it was
detected, never a crash or a NaN result; the colliding rings (Gray et al. 2001) break up
without artificial stress and hold together with it.
"""

from pathlib import Path

import numpy as np
import pytest

import sphstudy
from solver import artificial_stress, neighbours
from solver.kernels import CUBIC_SPLINE, WENDLAND_C2, kernel_w
from solver.simulation import Numerics, Simulation, State
from solver.materials import material_row
from sphstudy.runner.scene import build_scene
from sphstudy.verify.stability import CRITERIA
from tiny_specs import put, tiny_1d_spec

STABILITY = Path(__file__).resolve().parents[1] / "studies" / "stability"


def _principal_state(angle, a, b):
    """Deviator-plus-pressure of a stress with principal values a, b at ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    q = np.array([[c, -s], [s, c]])
    sigma = q @ np.diag([a, b]) @ q.T
    p = -0.5 * np.trace(sigma)
    return p, sigma + p * np.eye(2), q


@pytest.mark.parametrize("angle", [0.0, 0.3, 1.2, -2.0])
def test_artificial_stress_acts_on_tensile_principal_stresses_only(angle):
    eps, rho = 0.3, 2.0
    p, dev, q = _principal_state(angle, 5.0, -3.0)  # one tensile, one compressive
    R = np.zeros((1, 2, 2))
    artificial_stress.artificial_stress(np.array([p]), dev[None], np.array([rho]), eps, R)
    expected = q @ np.diag([-eps * 5.0 / rho**2, 0.0]) @ q.T
    np.testing.assert_allclose(R[0], expected, atol=1e-14)
    p, dev, _ = _principal_state(angle, -1.0, -2.0)  # all compressive: nothing
    artificial_stress.artificial_stress(np.array([p]), dev[None], np.array([rho]), eps, R)
    assert np.all(R == 0.0)
    R1 = np.zeros((2, 1, 1))  # 1D and a fluid (no deviator rows)
    artificial_stress.artificial_stress(np.array([-4.0, 4.0]), np.zeros((0, 1, 1)),
                                        np.array([rho, rho]), eps, R1)
    np.testing.assert_allclose(R1[:, 0, 0], [-eps * 4.0 / rho**2, 0.0])


def _stretched_block(kernel, stress_epsilon):
    """A 2D elastic block under uniform tension with random velocities."""
    rng = np.random.default_rng(3)
    dx = 1.0
    g = (np.arange(12) + 0.5) * dx
    x = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    x += 0.1 * dx * (rng.random(x.shape) - 0.5)
    n = len(x)
    row = material_row(rho0=1.0, c0=1.0, s=0.0, gamma0=0.0, gamma1=0.0, pmin=-10.0,
                       shear_modulus=0.4, yield_stress=np.inf)
    state = State.create(x, 0.2 * (rng.random(x.shape) - 0.5), np.full(n, 0.8),
                         np.full(n, 0.1), np.ones(n), np.zeros(n, np.int64),
                         h=np.full(n, 1.5), strength=True, keep_grad=False, track_plastic=False)
    state.S[:, 0, 0], state.S[:, 1, 1], state.S[:, 0, 1] = 0.05, -0.05, 0.02
    state.S[:, 1, 0] = 0.02
    num = Numerics(dim=2, spacing=dx, kernel=kernel, h_vary=False, stress_epsilon=stress_epsilon)
    sim = Simulation(state, row[None], num)
    sim.evaluate()
    return sim


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_artificial_stress_conserves_momentum_and_energy(kernel):
    """The repulsive term is antisymmetric in the momentum sum and its work enters the
    energy sum, so total momentum and energy rates vanish to round-off."""
    with_as, without = _stretched_block(kernel, 0.3), _stretched_block(kernel, 0.0)
    for sim in (with_as, without):
        s = sim.state
        force = s.m[:, None] * s.dv
        assert np.abs(force.sum(axis=0)).max() < 1e-13 * np.abs(force).sum()
        power = s.m * (np.sum(s.v * s.dv, axis=1) + s.de)
        assert abs(power.sum()) < 1e-13 * np.abs(power).sum()
    assert np.all(with_as._R[:, 0, 0] < 0.0)  # the block is in tension: R acts
    assert not np.allclose(with_as.state.dv, without.state.dv)
    assert without._R.shape[0] == 0  # off: nothing allocated


def test_repulsion_factor_is_one_at_the_spacing():
    """f_ij = W(r, h) / W(h / h_inp, h): 1 at one spacing whatever h (the pair loop uses
    W(r, h) h^d / W(1/h_inp, 1))."""
    for h_inp in (1.2, 1.5, 2.0):
        w_dp = kernel_w(CUBIC_SPLINE, 1.0 / h_inp, 1.0, 2)
        for h in (0.3, 1.0, 7.0):
            assert kernel_w(CUBIC_SPLINE, h / h_inp, h, 2) * h * h / w_dp == pytest.approx(1.0)


def _ring_spec(stress):
    spec = sphstudy.load_spec(STABILITY / "rings.yaml")
    spec = put(spec.model_dump(by_alias=True), "particles.spacing", 0.002)
    spec = put(spec, "output.snapshots.interval", None)
    if not stress:
        spec = put(spec, "artificial_stress", None)
    return sphstudy.parse_spec(spec)


def test_rings_break_up_without_artificial_stress_and_hold_with_it():
    plain = sphstudy.run(_ring_spec(False)).attrs
    held = sphstudy.run(_ring_spec(True)).attrs
    assert plain["status"] == "unstable" and plain["unstable_criterion"] == "clumping"
    assert plain["classification"].startswith("unstable: clumping")
    assert f"step {plain['detected_step']}" in plain["classification"]
    assert 0 < plain["detected_time"] < plain["end_time"] * (1 + 1e-12)
    assert held["classification"] == "stable" and held["max_clumped_fraction"] == 0.0
    assert held["closest_pair"] > 2 * plain["closest_pair"]
    for a in (plain, held):
        assert a["max_energy_error"] < 1e-4


def _classify(**overrides):
    spec = tiny_1d_spec()
    for path, value in overrides.items():
        spec = put(spec, path, value)
    return sphstudy.run(sphstudy.parse_spec(spec)).attrs


def test_each_check_classifies_and_stops_with_step_and_time():
    stable = _classify()
    assert stable["classification"] == "stable" and stable["unstable_criterion"] == ""
    assert stable["detected_step"] == -1 and np.isnan(stable["detected_time"])
    cases = {
        "energy": {"control.energy_tolerance": 1e-15},
        "clumping": {"control.min_distance": 0.999, "control.clump_fraction": 1e-6},
        "runaway": {"control.max_velocity": 1.0},
        "dt_collapse": {"control.min_dt": 1.0},
    }
    for criterion, overrides in cases.items():
        a = _classify(**overrides)
        assert a["status"] == "unstable" and a["unstable_criterion"] == criterion, a["reason"]
        assert a["classification"] == f"unstable: {a['reason']}"
        assert a["detected_step"] == a["steps"] and a["detected_time"] == a["end_time"]
        assert criterion in CRITERIA


def test_hugoniot_singularity_is_reported_not_nan():
    tree = sphstudy.run(sphstudy.load_spec(STABILITY / "hugoniot_limit.yaml"))
    a = tree.attrs
    assert a["unstable_criterion"] == "eos_singularity" and a["eos_limited"] > 0
    hist = tree["history"].ds
    assert np.all(np.isfinite(hist["total_energy"].values))
    assert np.all(np.isfinite(tree["snapshots"].ds["position"].values))


def test_clumping_measure_is_one_on_a_lattice_and_zero_for_a_coincident_pair():
    from solver.diagnostics import closest_pair_fraction

    g = (np.arange(10) + 0.5) * 0.1
    x = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    m, rho, h = np.full(100, 0.02), np.full(100, 2.0), np.full(100, 0.15)  # (m/rho)^(1/2) = 0.1
    out = np.empty(100)
    closest_pair_fraction(x, m, rho, h, *neighbours.build_cells(x, h), np.empty((2, 100, 1)),
                          out)
    np.testing.assert_allclose(out, 1.0, rtol=1e-12)
    x[1] = x[0] + [0.0, 1e-3]
    closest_pair_fraction(x, m, rho, h, *neighbours.build_cells(x, h), np.empty((2, 100, 1)),
                          out)
    assert out[0] == pytest.approx(0.01) and out[1] == pytest.approx(0.01)


@pytest.mark.parametrize("dim", [2, 3])
def test_clumping_measure_is_the_all_pairs_minimum_for_any_number_of_chunks(dim):
    from solver.diagnostics import closest_pair_fraction

    rng = np.random.default_rng(dim)
    n = 400
    x = rng.random((n, dim))
    h = (0.05 if dim == 2 else 0.12) * (1.0 + rng.random(n))  # h varies twofold
    m, rho = 1.0 + rng.random(n), 2.0 + rng.random(n)
    d = (m / rho) ** (1.0 / dim)
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)
    ratio = np.where((r < h[:, None] + h[None]) & ~np.eye(n, dtype=bool),
                     r / (0.5 * (d[:, None] + d[None])), np.inf)
    expected = ratio.min(axis=1)
    assert np.isfinite(expected).all() and np.isinf(ratio).any()  # some pairs out of reach
    out = np.empty(n)
    for chunks in (1, 2, 5):
        closest_pair_fraction(x, m, rho, h, *neighbours.build_cells(x, h),
                              np.empty((chunks, n, 1)), out)
        np.testing.assert_allclose(out, expected, rtol=1e-14)


def test_jitter_is_seeded_bounded_and_keeps_regions():
    base = tiny_1d_spec()
    plain = build_scene(sphstudy.parse_spec(base)).state
    jittered = [build_scene(sphstudy.parse_spec(put(put(tiny_1d_spec(), "particles.jitter", 0.3),
                                                     "particles.seed", seed))).state
                for seed in (1, 1, 2)]
    np.testing.assert_array_equal(jittered[0].x, jittered[1].x)
    assert not np.array_equal(jittered[0].x, jittered[2].x)
    shift = np.abs(jittered[0].x - plain.x) / 1.0e-4
    assert 0.1 < shift.max() <= 0.15 and np.array_equal(jittered[0].mat, plain.mat)


def test_ring_shape_area_and_membership():
    from sphstudy.runner import geometry

    ring = geometry.Shape("ring", {"inner_radius": 1.0, "outer_radius": 2.0})
    assert geometry.measure(ring, 2) == pytest.approx(3.0 * np.pi)
    p = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, -1.99], [2.01, 0.0], [0.7, 0.7]])
    assert list(geometry.contains_local(ring, p)) == [False, True, True, False, False]
    with pytest.raises(sphstudy.SpecError, match="outer radius"):
        spec = sphstudy.load_spec(STABILITY / "rings.yaml").model_dump(by_alias=True)
        sphstudy.parse_spec(put(spec, "regions.left.shape.outer_radius", 0.02))


def test_cubic_spline_pairs_at_40_neighbours_where_wendland_does_not():
    base = sphstudy.load_spec(STABILITY / "pairing.yaml")
    cubic = sphstudy.run(base).attrs
    wendland = sphstudy.run(base.model_copy(update={"kernel": "wendland_c2"})).attrs
    assert cubic["unstable_criterion"] == "clumping"
    assert wendland["classification"] == "stable"
    assert wendland["closest_pair"] > 2 * cubic["closest_pair"]
