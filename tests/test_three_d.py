"""The 3D solver as a whole (solver/): conservation with every pair option at once, and
the artificial stress of the full 3D tensor.

The scenes are small and built directly as solver arrays; the 3D specs, scenes and
exact answers are in test_planar.py and test_disconnect.py.
"""

import numpy as np
import pytest

from solver.artificial_stress import artificial_stress
from solver.coupling import NORMAL_STRESS, PairCoupling
from solver.kernels import CUBIC_SPLINE, WENDLAND_C4
from solver.materials import material_row
from solver.simulation import Numerics, Simulation, State

RHO0, C0 = 2.703, 5.24e5  # aluminium, CGS
G, Y = 2.65e11, 2.75e9


def _totals(s):
    mom = (s.m[:, None] * s.v).sum(axis=0)
    energy = (s.m * (0.5 * (s.v * s.v).sum(axis=1) + s.e)).sum()
    return mom, energy


@pytest.mark.parametrize("kernel, factor, sum_density", [(CUBIC_SPLINE, 0.5, False),
                                                         (WENDLAND_C4, -1.0, False),
                                                         (CUBIC_SPLINE, 2.0, True)])
def test_two_colliding_blocks_conserve_with_every_option(kernel, factor, sum_density):
    """Two jittered blocks in two groups, one in oblique motion against the other, with
    strength, artificial stress, variable h and a disconnect factor, and pmin failure
    cutting damaged pairs (not with ``sum_mW``, whose density deficit at a free surface
    is a tension that fails every surface particle at once): momentum to 1e-12 of the
    largest |p| and energy to 1e-3."""
    rng = np.random.default_rng(7)
    dx = 0.1
    k = np.meshgrid(np.arange(6), np.arange(6), np.arange(6), indexing="ij")
    block = np.column_stack([(a.ravel() + 0.5) * dx for a in k])
    x = np.vstack([block, block + np.array([0.6, 0.05, -0.03])])
    x += 0.1 * dx * rng.uniform(-1.0, 1.0, x.shape)
    n = len(x)
    group = np.repeat([0, 1], n // 2)
    v = np.zeros((n, 3))
    v[group == 0] = [8.0e4, 2.0e4, -1.0e4]
    table = np.vstack([material_row(rho0=RHO0, c0=C0, s=1.4, gamma0=1.97, gamma1=0.0,
                                    pmin=-5.0e9, shear_modulus=G, yield_stress=Y)] * 2)
    state = State.create(x, v, np.full(n, RHO0), np.zeros(n), np.full(n, RHO0 * dx**3), group,
                         h=np.full(n, 1.5 * dx), strength=True, keep_grad=False,
                         track_plastic=True, group=group, ngroups=2, failure=not sum_density)
    coupling = PairCoupling(np.array([[1.0, 1.0 - factor], [1.0 - factor, 1.0]]), True,
                            NORMAL_STRESS, not sum_density, True)
    numerics = Numerics(dim=3, spacing=dx, kernel=kernel, sum_density=sum_density,
                        stress_epsilon=0.3)
    sim = Simulation(state, table, numerics, coupling)
    sim.initialise()
    mom0, e0 = _totals(state)
    scale = np.abs(state.m[:, None] * state.v).max() * n
    for _ in range(60):
        sim.step()
        assert sim.status is None, sim.status
    mom, e = _totals(sim.state)
    assert np.abs(mom - mom0).max() <= 1e-12 * scale
    assert abs(e - e0) <= 1e-3 * e0
    s = sim.state
    assert np.abs(s.S).max() > 0.1 * Y  # the blocks did load each other
    assert np.all(np.isfinite(s.S)) and np.array_equal(s.S, np.swapaxes(s.S, 1, 2))
    assert np.abs(np.trace(s.S, axis1=1, axis2=2)).max() <= 1e-9 * Y


def test_artificial_stress_3d_is_built_in_the_principal_frame():
    """R of a rotated stress is the rotated R, and along principal axes each tensile
    principal stress gets -epsilon sigma / rho^2 (compressive ones none)."""
    rng = np.random.default_rng(2)
    n, eps = 20, 0.3
    rho = rng.uniform(2.0, 3.0, n)
    lam = rng.normal(0.0, 1e9, (n, 3))
    p = -lam.mean(axis=1)  # sigma = -p I + S with S traceless
    Q = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    sigma = Q @ (lam[:, :, None] * np.eye(3)) @ np.swapaxes(Q, 1, 2)
    S = sigma + p[:, None, None] * np.eye(3)
    R = np.empty((n, 3, 3))
    artificial_stress(p, S, rho, eps, R)
    principal = np.where(lam > 0.0, -eps * lam / rho[:, None] ** 2, 0.0)
    expected = Q @ (principal[:, :, None] * np.eye(3)) @ np.swapaxes(Q, 1, 2)
    np.testing.assert_allclose(R, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    assert np.array_equal(R, np.swapaxes(R, 1, 2))
    # a fluid (no deviator): isotropic tension -P > 0 gives R = -eps (-P) / rho^2 I
    fluid = np.empty((2, 3, 3))
    artificial_stress(np.array([-1e9, 1e9]), np.zeros((0, 3, 3)), rho[:2], eps, fluid)
    np.testing.assert_allclose(fluid[0], -eps * 1e9 / rho[0] ** 2 * np.eye(3), rtol=1e-12)
    assert np.all(fluid[1] == 0.0)


def test_3d_stress_outputs_are_those_of_the_full_tensor():
    """``stressd`` carries the six components in its labelled order, ``sqrt_J2`` is
    sqrt(S:S / 2) and ``maxps`` the largest eigenvalue of -P I + S."""
    from solver import derived

    rng = np.random.default_rng(4)
    n = 12
    S = rng.normal(0.0, 1e9, (n, 3, 3))
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    S -= np.trace(S, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
    rho = RHO0 * rng.uniform(0.99, 1.01, n)
    table = material_row(rho0=RHO0, c0=C0, s=1.4, gamma0=1.97, gamma1=0.0, pmin=-1e10,
                         shear_modulus=G, yield_stress=Y)[None, :]
    state = State.create(rng.normal(size=(n, 3)), np.zeros((n, 3)), rho, np.zeros(n),
                         np.ones(n), np.zeros(n, np.int64), h=np.ones(n), strength=True,
                         keep_grad=False, track_plastic=False)
    state.S[:] = S
    out = derived.particle_variables(state, table, {"d": "deviator", "j": "sqrt_second_invariant",
                                                    "m": "max_principal_stress", "p": "pressure"},
                                     np.arange(n))
    labels = derived.stress_components(3)
    index = {"x": 0, "y": 1, "z": 2}
    for k, label in enumerate(labels):
        np.testing.assert_array_equal(out["d"][:, k], S[:, index[label[0]], index[label[1]]])
    np.testing.assert_allclose(out["j"], np.sqrt(0.5 * np.einsum("nab,nab->n", S, S)), rtol=1e-14)
    sigma = S - out["p"][:, None, None] * np.eye(3)
    np.testing.assert_allclose(out["m"], np.linalg.eigvalsh(sigma)[:, -1], rtol=1e-12)
    assert sorted(labels) == sorted({"xx", "yy", "zz", "xy", "yz", "xz"})
