"""Tests of elastic-perfectly-plastic strength (docs/model.md section 4): the von Mises radial
return, the Jaumann stress rate, its objectivity under a rigid SPH rotation, and a body in
uniform translation through the full integrator.

Conventions: ``grad[i, a, b] = dv^a/dx^b``; ``S`` holds the dim x dim block, the whole
tensor in 3D; 2D is plane strain (``S_zz = -(S_xx + S_yy)``), 1D is uniaxial strain
(``S_yy = S_zz = -S_xx/2``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from solver import forces, neighbours, strength
from solver.coupling import NO_COUPLING
from solver.kernels import CUBIC_SPLINE, SUPPORT, cubic_dw
from solver.materials import material_row
from solver.simulation import Numerics, Simulation, State

NO_DAMAGE = np.zeros(0)  # no failure model: damage has no rows
NO_HOOP = np.zeros(0)  # not axisymmetric: no hoop strain rate

RHO0, C0, S_HUG, GAMMA0 = 2.703, 5.24e5, 1.40, 1.97  # aluminium, CGS
G_AL, Y_AL = 2.65e11, 2.75e9
G_FE, Y_FE = 8.0e11, 6.0e9


def table_of(*pairs):
    return np.vstack([
        material_row(rho0=RHO0, c0=C0, s=S_HUG, gamma0=GAMMA0, gamma1=0.0, pmin=-1e10,
                     shear_modulus=g, yield_stress=y)
        for g, y in pairs
    ])


def full3(S):
    """The 3x3 deviator of each particle from the stored block."""
    n, dim = S.shape[:2]
    out = np.zeros((n, 3, 3))
    if dim == 3:
        out[:] = S
    elif dim == 1:
        out[:, 0, 0] = S[:, 0, 0]
        out[:, 1, 1] = out[:, 2, 2] = -0.5 * S[:, 0, 0]
    else:
        out[:, :2, :2] = S
        out[:, 2, 2] = -(S[:, 0, 0] + S[:, 1, 1])
    return out


def j2(S):
    s3 = full3(S)
    return 0.5 * np.einsum("nab,nab->n", s3, s3)


# --------------------------------------------------------------------------- radial return


def _random_deviators(rng, n, dim):
    """Symmetric (n, dim, dim) blocks; traceless in 3D (2D and 1D carry S_zz implicitly)."""
    S = rng.normal(size=(n, dim, dim))
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    if dim == 3:
        S -= np.trace(S, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
    return S


@pytest.mark.parametrize("dim", [2, 3])
def test_radial_return(dim):
    table = table_of((G_AL, Y_AL), (G_FE, Y_FE))
    rng = np.random.default_rng(3)
    n = 64
    mat = (np.arange(n) % 2).astype(np.int64)
    y = table[mat, 7]
    g = table[mat, 6]
    S = _random_deviators(rng, n, dim)
    # scale each deviator to a chosen sqrt(3 J2) / Y between 0.2 and 5
    target = np.where(np.arange(n) % 4 < 2, rng.uniform(1.01, 5.0, n), rng.uniform(0.2, 0.99, n))
    S *= (target * y / np.sqrt(3.0 * j2(S)))[:, None, None]
    before = S.copy()
    seq = np.sqrt(3.0 * j2(before))
    eps = np.full(n, 0.25)
    strength.radial_return(S, mat, table, NO_DAMAGE, eps)
    above = seq > y
    assert above.sum() == n // 2
    np.testing.assert_allclose(np.sqrt(3.0 * j2(S[above])), y[above], rtol=1e-12, atol=0)
    # direction kept: S is a positive multiple of the old deviator, S_zz included
    f = (y / seq)[above]
    np.testing.assert_allclose(full3(S[above]), full3(before[above]) * f[:, None, None],
                               rtol=1e-13, atol=1e-13 * y.max())
    assert np.array_equal(S[~above], before[~above])
    np.testing.assert_allclose(eps[above], 0.25 + (seq - y)[above] / (3.0 * g[above]), rtol=1e-13)
    assert np.all(eps[~above] == 0.25)
    assert np.array_equal(S, np.swapaxes(S, 1, 2))


def test_radial_return_1d():
    table = table_of((G_AL, Y_AL))
    sxx = np.array([3.0 * Y_AL, -2.0 * Y_AL, 0.7 * Y_AL, -0.6 * Y_AL, 0.0])
    S = sxx.reshape(-1, 1, 1).copy()
    mat = np.zeros(len(sxx), dtype=np.int64)
    eps = np.zeros(len(sxx))
    strength.radial_return(S, mat, table, NO_DAMAGE, eps)
    seq = 1.5 * np.abs(sxx)  # sqrt(3 J2) with J2 = 3/4 Sxx^2
    over = seq > Y_AL
    np.testing.assert_allclose(np.abs(S[over, 0, 0]), 2.0 * Y_AL / 3.0, rtol=1e-12)
    assert np.all(np.sign(S[:, 0, 0]) == np.sign(sxx))
    assert np.array_equal(S[~over, 0, 0], sxx[~over])
    np.testing.assert_allclose(eps[over], (seq[over] - Y_AL) / (3.0 * G_AL), rtol=1e-13)
    assert np.all(eps[~over] == 0.0)


def test_radial_return_without_plastic_strain_array():
    table = table_of((G_AL, Y_AL))
    S = np.array([[[2.0 * Y_AL, 0.5 * Y_AL], [0.5 * Y_AL, -Y_AL]]])
    no_eps = np.zeros(0)
    strength.radial_return(S, np.zeros(1, dtype=np.int64), table, NO_DAMAGE, no_eps)
    assert no_eps.shape == (0,)
    assert math.sqrt(3.0 * j2(S)[0]) == pytest.approx(Y_AL, rel=1e-12)


# --------------------------------------------------------------------------- stress rate


def jaumann_reference(S, grad, g):
    """dS/dt of the model computed in 3D with numpy (edot_zz = 0, no out-of-plane spin)."""
    n, dim = S.shape[:2]
    L = np.zeros((n, 3, 3))
    L[:, :dim, :dim] = grad
    D = 0.5 * (L + np.swapaxes(L, 1, 2))
    W = 0.5 * (L - np.swapaxes(L, 1, 2))
    tr = np.trace(D, axis1=1, axis2=2)
    s3 = full3(S)
    dev = D - tr[:, None, None] / 3.0 * np.eye(3)
    return 2.0 * g[:, None, None] * dev + W @ s3 - s3 @ W


def _rate(S, grad, mat, table):
    dS = np.full_like(S, np.nan)
    strength.stress_rate(S, grad, mat, table, NO_DAMAGE, NO_HOOP, dS)
    return dS


def test_stress_rate_pure_shear_2d():
    table = table_of((G_AL, Y_AL), (G_FE, Y_FE))
    mat = np.array([0, 1, 0], dtype=np.int64)
    g = table[mat, 6]
    grad = np.array([[[1.0, 0.3], [0.3, -0.4]], [[0.0, 2.0], [2.0, 0.0]], [[0.5, -1.2], [-1.2, 0.9]]])
    S = np.array([[[1e9, 3e8], [3e8, -4e8]]] * 3)  # no spin: S must not enter
    dS = _rate(S, grad, mat, table)
    tr = grad[:, 0, 0] + grad[:, 1, 1]
    expected = 2.0 * g[:, None, None] * (grad - tr[:, None, None] / 3.0 * np.eye(2))
    np.testing.assert_allclose(dS, expected, rtol=1e-14, atol=1e-14 * np.abs(expected).max())
    # plane strain: the implied dS_zz = -(dS_xx + dS_yy) is -2G tr/3
    np.testing.assert_allclose(-(dS[:, 0, 0] + dS[:, 1, 1]), -2.0 * g * tr / 3.0, rtol=1e-13)


def test_stress_rate_1d():
    table = table_of((G_AL, Y_AL), (G_FE, Y_FE))
    mat = np.array([0, 1], dtype=np.int64)
    grad = np.array([[[2.5]], [[-7.0]]])
    S = np.array([[[1e9]], [[-3e8]]])
    dS = _rate(S, grad, mat, table)
    np.testing.assert_allclose(dS[:, 0, 0], 4.0 * table[mat, 6] / 3.0 * grad[:, 0, 0], rtol=1e-15)


def test_stress_rate_pure_spin_is_a_rotation():
    table = table_of((G_AL, Y_AL))
    w = np.array([1.0, -3.0, 0.25])
    grad = np.zeros((3, 2, 2))
    grad[:, 0, 1] = -w  # v = w (-y, x)
    grad[:, 1, 0] = w
    S = np.array([[[1e9, 3e8], [3e8, -4e8]], [[-2e9, 1e9], [1e9, 5e8]], [[0.0, 7e8], [7e8, 0.0]]])
    mat = np.zeros(3, dtype=np.int64)
    dS = _rate(S, grad, mat, table)
    om = 0.5 * (grad - np.swapaxes(grad, 1, 2))
    np.testing.assert_allclose(dS, om @ S - S @ om, rtol=1e-14, atol=1e-14 * 1e9)
    # J2 unchanged at first order: S:dS = 0 over the full 3D tensors
    sds = np.einsum("nab,nab->n", full3(S), full3(dS))
    scale = np.einsum("nab,nab->n", full3(S), full3(S)) * np.abs(w)
    assert np.all(np.abs(sds) <= 1e-15 * scale)
    # and the rate is that of a rigid rotation of S at angular speed w
    theta = 1e-6
    for k in range(3):
        c, s = math.cos(w[k] * theta), math.sin(w[k] * theta)
        R = np.array([[c, -s], [s, c]])
        fd = (R @ S[k] @ R.T - R.T @ S[k] @ R) / (2.0 * theta)
        np.testing.assert_allclose(dS[k], fd, rtol=0, atol=1e-7 * np.abs(S[k]).max() * abs(w[k]))


def test_stress_rate_3d_matches_the_reference_and_keeps_the_deviator():
    """The full 3D rate (3D spin, no plane-strain assumption) against numpy's: symmetric
    to the last bit and traceless to round-off."""
    table = table_of((G_AL, Y_AL), (G_FE, Y_FE))
    rng = np.random.default_rng(12)
    n = 50
    mat = rng.integers(0, 2, n).astype(np.int64)
    grad = rng.normal(size=(n, 3, 3)) * 1e3
    S = _random_deviators(rng, n, 3) * 1e9
    dS = _rate(S, grad, mat, table)
    ref = jaumann_reference(S, grad, table[mat, 6])
    scale = np.abs(ref).max()
    np.testing.assert_allclose(dS, ref, rtol=0, atol=1e-13 * scale)
    assert np.array_equal(dS, np.swapaxes(dS, 1, 2))
    assert np.abs(np.trace(dS, axis1=1, axis2=2)).max() <= 1e-13 * scale
    # a pure spin leaves J2 unchanged at first order: S:dS = 0
    spin = grad - np.swapaxes(grad, 1, 2)
    dS = _rate(S, spin, mat, table)
    sds = np.einsum("nab,nab->n", S, dS)
    assert np.all(np.abs(sds) <= 1e-13 * np.einsum("nab,nab->n", S, S) * np.abs(spin).max())


def test_stress_rate_general_gradient_matches_3d_reference():
    table = table_of((G_AL, Y_AL), (G_FE, Y_FE))
    rng = np.random.default_rng(11)
    n = 50
    mat = rng.integers(0, 2, n).astype(np.int64)
    grad = rng.normal(size=(n, 2, 2)) * 1e3
    S = rng.normal(size=(n, 2, 2)) * 1e9
    S[:, 1, 0] = S[:, 0, 1]
    dS = _rate(S, grad, mat, table)
    ref = jaumann_reference(S, grad, table[mat, 6])
    scale = np.abs(ref).max()
    np.testing.assert_allclose(dS, ref[:, :2, :2], rtol=0, atol=1e-13 * scale)
    # the rate stays traceless in 3D and symmetric
    np.testing.assert_allclose(-(dS[:, 0, 0] + dS[:, 1, 1]), ref[:, 2, 2], rtol=0, atol=1e-13 * scale)
    assert np.all(dS[:, 0, 1] == dS[:, 1, 0])


# --------------------------------------------------------------------------- objectivity


def _lattice_moment(h_over_dx):
    """lambda = -sum_j V_j (x_ij)^2 W'(r)/r over a full square lattice (dx = 1)."""
    n = int(math.ceil(SUPPORT * h_over_dx)) + 1
    acc = 0.0
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            r = math.hypot(i, j)
            if 0.0 < r < SUPPORT * h_over_dx:
                acc += i * i * cubic_dw(r, h_over_dx, 2) / r
    return -acc


def _sph_gradient(x, v, m, rho, h, grad, work):
    """The solver's velocity gradient: ``pair_rates`` on the particles in cell order."""
    p, csq, sig, dv, drho, de, nn, mumax = work
    cells = neighbours.build_cells(x, h)
    order = cells[4]
    stats = np.zeros((0, 1, 4), dtype=np.int32)
    # no artificial stress, correction, groups or damage: those arguments are None
    forces.pair_rates(x[order], v[order], m[order], rho[order], h[order], p[order],
                      np.sqrt(csq[order]), sig[order], None, None, None, None, None, True, CUBIC_SPLINE,
                      1.0, 2.0, 0.01, *cells, NO_COUPLING, (4.0, 1.0),
                      np.empty((numba.get_num_threads(), len(x), forces.columns(x.shape[1], True, False, 0)[-1])),
                      dv, drho, de, grad, None, nn, mumax, stats)


def test_rigid_rotation_is_objective():
    """A disk in rigid rotation keeps |S| and carries S round with the body.

    The disk (radius 12 spacings, h = 1.5 spacings) turns a quarter turn at angular speed
    omega; every particle starts with the same deviator S0. S is integrated with the
    solver's SPH velocity gradient (``pair_rates``), its Jaumann rate (``stress_rate``) and
    Heun's method, the positions being rotated exactly. Only INTERIOR particles, whose 2h
    support lies entirely inside the disk, are checked: at a free surface the SPH gradient
    sum is missing the outside neighbours, so the gradient of even a linear field is wrong
    there (its symmetric part is not zero for a rigid spin) and an edge particle sees a
    spurious strain rate that changes J2. In the interior the lattice is complete and the
    gradient of the linear field v = omega (-y, x) is exactly lambda times the true one,
    lambda = -sum_j V_j x_ij^2 W'/r being the kernel's discrete second moment (1.0067 for
    h = 1.5 dx). The interior spin is then lambda omega: J2 is exactly invariant (no
    spurious strain rate), and S turns by lambda pi/2, which is what the test measures.
    """
    dx, h_over_dx, radius_cells = 0.1, 1.5, 12
    omega = 2.0
    nsteps = 320
    k = np.arange(-radius_cells, radius_cells + 1)
    X, Y = np.meshgrid(k * dx, k * dx, indexing="ij")
    keep = np.hypot(X, Y) <= radius_cells * dx * (1 + 1e-12)
    x0 = np.column_stack([X[keep], Y[keep]])
    n = len(x0)
    radius = radius_cells * dx
    interior = np.hypot(x0[:, 0], x0[:, 1]) + SUPPORT * h_over_dx * dx <= radius * (1 + 1e-12)
    assert interior.sum() > 200 and (~interior).sum() > 100

    rho = np.full(n, RHO0)
    m = np.full(n, RHO0 * dx * dx)
    h = np.full(n, h_over_dx * dx)
    mat = np.zeros(n, dtype=np.int64)
    table = table_of((G_AL, 1e30))  # never yields
    work = (np.zeros(n), np.full(n, C0 * C0), np.zeros((n, 2, 2)), np.zeros((n, 2)),
            np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n))

    def kinematics(t):
        c, s = math.cos(omega * t), math.sin(omega * t)
        x = np.ascontiguousarray(x0 @ np.array([[c, -s], [s, c]]).T)
        v = omega * np.column_stack([-x[:, 1], x[:, 0]])
        return x, v

    S0 = np.array([[1e9, 3e8], [3e8, -4e8]])
    S = np.tile(S0, (n, 1, 1))
    j2_0 = j2(S)
    grad = np.zeros((n, 2, 2))
    k1 = np.zeros_like(S)
    k2 = np.zeros_like(S)
    t_end = 0.5 * math.pi / omega
    dt = t_end / nsteps

    x, v = kinematics(0.0)
    _sph_gradient(x, v, m, rho, h, grad, work)
    lam = (grad[interior, 1, 0] - grad[interior, 0, 1]) / (2.0 * omega)
    lam_lattice = _lattice_moment(h_over_dx)
    np.testing.assert_allclose(lam, lam_lattice, rtol=1e-12)
    # interior gradient is a pure spin: no strain rate at all, to round-off
    sym = 0.5 * (grad[interior] + np.swapaxes(grad[interior], 1, 2))
    assert np.abs(sym).max() <= 1e-12 * omega

    lam_history = []
    for step in range(nsteps):
        strength.stress_rate(S, grad, mat, table, NO_DAMAGE, NO_HOOP, k1)
        S_pred = S + dt * k1
        x, v = kinematics((step + 1) * dt)
        _sph_gradient(x, v, m, rho, h, grad, work)
        lam_history.append((grad[interior, 1, 0] - grad[interior, 0, 1]).mean() / (2.0 * omega))
        strength.stress_rate(S_pred, grad, mat, table, NO_DAMAGE, NO_HOOP, k2)
        S = S + 0.5 * dt * (k1 + k2)

    # lambda is a property of the (rotating) complete lattice: constant in time
    np.testing.assert_allclose(lam_history, lam_lattice, rtol=1e-10)

    drift = np.abs(np.sqrt(j2(S)) / np.sqrt(j2_0) - 1.0)
    assert drift[interior].max() < 1e-6, drift[interior].max()

    def rotated(angle):
        c, s = math.cos(angle), math.sin(angle)
        R = np.array([[c, -s], [s, c]])
        return R @ S0 @ R.T

    norm0 = np.linalg.norm(S0)
    Si = S[interior]
    # against the rotation the SPH spin actually applies, lambda * pi / 2 ...
    err_sph = np.linalg.norm(Si - rotated(lam_lattice * 0.5 * math.pi), axis=(1, 2)).max() / norm0
    # Heun's phase error over the run, pi^3 / (6 N^2) in the doubled angle, bounds this
    assert err_sph < 2.0 * math.pi**3 / (6.0 * nsteps**2)
    # ... and against the exact quarter turn: off by exactly the lattice factor
    err_exact = np.linalg.norm(Si - rotated(0.5 * math.pi), axis=(1, 2)) / norm0
    a, b = 0.5 * (S0[0, 0] - S0[1, 1]), S0[0, 1]
    delta = (lam_lattice - 1.0) * 0.5 * math.pi
    predicted = 2.0 * math.sqrt(2.0) * math.hypot(a, b) * abs(math.sin(delta)) / norm0
    np.testing.assert_allclose(err_exact, predicted, rtol=1e-2)
    assert err_exact.max() < 3.0 * (lam_lattice - 1.0)  # the whole deviation is the lattice factor
    # report the numbers (visible with pytest -s)
    print(f"\nobjectivity: n={n}, interior={interior.sum()}, lambda={lam_lattice:.9f}, "
          f"interior max |dsqrtJ2|/sqrtJ2={drift[interior].max():.3e}, "
          f"edge max={drift[~interior].max():.3e}, |S-R(lam)S0R^T|/|S0|={err_sph:.3e}, "
          f"|S-R S0 R^T|/|S0|={err_exact.max():.3e} (predicted {predicted:.3e})")


def _lattice_moment_3d(h_over_dx):
    """lambda = -sum_j V_j (x_ij)^2 W'(r)/r over a full cubic lattice (dx = 1): the
    lattice's second moment is lambda times the identity by cubic symmetry."""
    n = int(math.ceil(SUPPORT * h_over_dx)) + 1
    k = np.arange(-n, n + 1, dtype=float)
    X, Y, Z = np.meshgrid(k, k, k, indexing="ij")
    r = np.sqrt(X * X + Y * Y + Z * Z).ravel()
    inside = (r > 0.0) & (r < SUPPORT * h_over_dx)
    dw = np.array([cubic_dw(q, h_over_dx, 3) for q in r[inside]])
    return -float(np.sum(X.ravel()[inside] ** 2 * dw / r[inside]))


def _rodrigues(axis, angle):
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k), k


def test_rigid_rotation_about_an_oblique_axis_is_objective_in_3d():
    """The 3D counterpart of :func:`test_rigid_rotation_is_objective`: a sphere (radius 7
    spacings) turns a quarter turn about the axis (1, 2, 3)/sqrt(14), every particle
    starting with the same full deviator S0 (shear in all three planes). In the interior
    the cubic lattice is complete and the SPH gradient of v = omega n x x is lambda times
    the true spin (lambda the 3D lattice moment): no strain rate, so sqrt(J2) keeps its
    value to 1e-6, and S turns about n by lambda pi/2 within Heun's phase error."""
    dx, h_over_dx, radius_cells = 0.1, 1.5, 7
    omega, nsteps = 2.0, 320  # Heun's gain, 1 + (2 omega dt)^4 / 8 a step, stays < 1e-6
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    k = (np.arange(-radius_cells, radius_cells + 1)) * dx
    x0 = np.stack([a.ravel() for a in np.meshgrid(k, k, k, indexing="ij")], axis=1)
    radius = radius_cells * dx
    x0 = x0[np.linalg.norm(x0, axis=1) <= radius * (1 + 1e-12)]
    n = len(x0)
    interior = np.linalg.norm(x0, axis=1) + SUPPORT * h_over_dx * dx <= radius * (1 + 1e-12)
    assert interior.sum() > 200 and (~interior).sum() > 500

    rho = np.full(n, RHO0)
    m = np.full(n, RHO0 * dx**3)
    h = np.full(n, h_over_dx * dx)
    mat = np.zeros(n, dtype=np.int64)
    table = table_of((G_AL, 1e30))  # never yields
    work = (np.zeros(n), np.full(n, C0 * C0), np.zeros((n, 3, 3)), np.zeros((n, 3)),
            np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n))
    _, K = _rodrigues(axis, 0.0)

    def kinematics(t):
        R, _ = _rodrigues(axis, omega * t)
        x = np.ascontiguousarray(x0 @ R.T)
        return x, omega * x @ K.T

    S0 = np.array([[1e9, 3e8, -2e8], [3e8, -4e8, 5e8], [-2e8, 5e8, -6e8]])
    S = np.tile(S0, (n, 1, 1))
    j2_0 = j2(S)
    grad = np.zeros((n, 3, 3))
    k1 = np.zeros_like(S)
    k2 = np.zeros_like(S)
    dt = 0.5 * math.pi / omega / nsteps
    lam = _lattice_moment_3d(h_over_dx)

    x, v = kinematics(0.0)
    _sph_gradient(x, v, m, rho, h, grad, work)
    np.testing.assert_allclose(grad[interior], np.broadcast_to(lam * omega * K, (interior.sum(), 3, 3)),
                               rtol=0, atol=1e-12 * omega)
    for step in range(nsteps):
        strength.stress_rate(S, grad, mat, table, NO_DAMAGE, NO_HOOP, k1)
        S_pred = S + dt * k1
        x, v = kinematics((step + 1) * dt)
        _sph_gradient(x, v, m, rho, h, grad, work)
        strength.stress_rate(S_pred, grad, mat, table, NO_DAMAGE, NO_HOOP, k2)
        S = S + 0.5 * dt * (k1 + k2)

    drift = np.abs(np.sqrt(j2(S)) / np.sqrt(j2_0) - 1.0)
    assert drift[interior].max() < 1e-6, drift[interior].max()
    R, _ = _rodrigues(axis, lam * 0.5 * math.pi)
    err = np.linalg.norm(S[interior] - R @ S0 @ R.T, axis=(1, 2)).max() / np.linalg.norm(S0)
    assert err < 2.0 * math.pi**3 / (6.0 * nsteps**2), err
    # the edge, with its incomplete kernels, does see a strain rate: the check has teeth
    assert drift[~interior].max() > 1e3 * drift[interior].max()
    print(f"\nobjectivity 3D: n={n}, interior={interior.sum()}, lambda={lam:.9f}, "
          f"interior max |dsqrtJ2|/sqrtJ2={drift[interior].max():.3e}, "
          f"edge max={drift[~interior].max():.3e}, |S-R(lam)S0R^T|/|S0|={err:.3e}")


# --------------------------------------------------------------------------- translation


@pytest.mark.parametrize("dim, sides", [(2, (10, 7)), (3, (7, 5, 6))])
def test_uniform_translation_through_the_integrator(dim, sides):
    dx = 0.1
    k = np.meshgrid(*[np.arange(s) for s in sides], indexing="ij")
    x0 = np.column_stack([(a.ravel() + 0.5) * dx for a in k]) + np.array([1.0, -0.4, 0.3])[:dim]
    n = len(x0)
    vel = np.array([1.0e5, -4.0e4, 2.5e4])[:dim]
    v = np.tile(vel, (n, 1))
    state = State.create(x0.copy(), v, np.full(n, RHO0), np.zeros(n), np.full(n, RHO0 * dx**dim),
                         np.zeros(n, dtype=np.int64), h=np.full(n, 1.5 * dx), strength=True,
                         keep_grad=False, track_plastic=True)
    table = table_of((G_AL, Y_AL))
    sim = Simulation(state, table, Numerics(dim=dim, spacing=dx))
    sim.initialise()
    p0 = state.p.copy()
    assert np.all(p0 == 0.0)  # rho0, e = 0 is the reference state
    for _ in range(50):
        sim.step()
        assert sim.status is None
    s = sim.state
    assert s.step == 50 and s.t > 0.0
    assert np.all(s.S == 0.0)
    assert np.all(s.dS == 0.0)
    assert np.all(s.eps_p == 0.0)
    np.testing.assert_allclose(s.rho, RHO0, rtol=1e-14)
    np.testing.assert_allclose(s.p, p0, rtol=0, atol=1e-14 * RHO0 * C0 * C0)
    np.testing.assert_allclose(s.e, 0.0, rtol=0, atol=1e-14 * C0 * C0)
    np.testing.assert_allclose(s.v, v, rtol=1e-14)
    assert np.all(s.nn > 0)
    shift = vel * s.t
    np.testing.assert_allclose(s.x, x0 + shift, rtol=1e-12, atol=0)
    np.testing.assert_allclose(s.x - x0, np.tile(shift, (n, 1)), rtol=1e-12, atol=1e-12 * dx)
    # the body really moved more than a spacing
    assert np.abs(shift).max() > dx
