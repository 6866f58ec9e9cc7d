"""The kernel-gradient correction (solver/correction.py; run spec ``gradient_correction``):
exact gradients of linear fields on a lattice, antisymmetric pair terms (momentum and
energy conserved to round-off on a disordered set), the floored inverse, and the 1D
convergence it exists for (docs/model.md section 2)."""

import copy
from pathlib import Path

import numba
import numpy as np
import pytest
import yaml

import sphstudy
from solver import forces, neighbours
from solver.correction import EIGEN_FLOOR, _floored_inverse, _inverse_2x2, correction_matrices
from solver.coupling import NO_COUPLING
from solver.kernels import CUBIC_SPLINE
from sphstudy.verify import exact
from sphstudy.verify.convergence import fit_power
import profiles as measure

STUDIES = Path(__file__).resolve().parents[1] / "studies"
H_OVER_DX = 1.5


def _lattice(dim, n, jitter=0.0, seed=0):
    """``n`` points a side on a unit lattice, optionally displaced at random."""
    axes = [np.arange(n, dtype=float)] * dim
    x = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    return x + jitter * np.random.default_rng(seed).uniform(-1.0, 1.0, x.shape)


def _rates(x, v, sig, p, correct, rho=None):
    """``pair_rates`` (cubic spline, fixed h = 1.5 spacings) on the particles put in cell
    order; returns the rates in the particles' own order and the corrections by particle."""
    n, dim = x.shape
    m = np.ones(n)
    rho = np.ones(n) if rho is None else rho
    h = np.full(n, H_OVER_DX)
    cells = neighbours.build_cells(x, h)
    order = cells[4]
    L = None
    if correct:
        L = np.empty((n, dim, dim))
        correction_matrices(x[order], m[order], rho[order], h[order], CUBIC_SPLINE, *cells, L)
    out = dict(dv=np.zeros((n, dim)), drho=np.zeros(n), de=np.zeros(n),
               grad=np.zeros((n, dim, dim)), nn=np.zeros(n, np.int64), mumax=np.zeros(n))
    c = np.ones(n)
    forces.pair_rates(x[order], v[order], m[order], rho[order], h[order], p[order], c[order],
                      None if sig is None else sig[order], None, L, None, None, None, True,
                      CUBIC_SPLINE, 1.0, 2.0, 0.01, *cells, NO_COUPLING, (4.0, 1.0),
                      np.empty((numba.get_num_threads(), n, forces.columns(dim, True, False, 0)[-1])),
                      out["dv"], out["drho"], out["de"], out["grad"], None, out["nn"],
                      out["mumax"], np.zeros((0, 1, 4), dtype=np.int32))
    corrections = None
    if correct:
        corrections = np.empty_like(L)
        corrections[order] = L
    return out, m, corrections


@pytest.mark.parametrize("dim, n, solid", [(1, 40, False), (1, 40, True), (2, 20, True),
                                           (3, 15, True)])
def test_linear_velocity_gradient_is_exact_in_the_interior(dim, n, solid):
    """A linear field v = A x: the corrected gradient is A to round-off wherever i and all
    its neighbours have full kernels; the uncorrected one misses by the kernel's moment
    deficit (1.2 % for the cubic spline at h = 1.5 spacings). For a solid (a zero stress
    here) and, corrected, for a fluid that keeps its gradient: the pair loop's variants
    that the other tests compile too (each variant costs 8-10 s of compilation)."""
    x = _lattice(dim, n)
    A = np.array([[0.3, -1.1, 0.4], [0.7, 0.2, -0.5], [-0.6, 0.9, 0.1]])[:dim, :dim]
    v = x @ A.T
    p = np.zeros(len(x))
    sig = np.zeros((len(x), dim, dim)) if solid else None
    interior = np.all((x >= 4 * H_OVER_DX) & (x <= n - 1 - 4 * H_OVER_DX), axis=1)
    assert interior.sum() >= 4
    errors = {}
    for correct in (False, True) if solid else (True,):
        out, _, _ = _rates(x, v, sig, p, correct)
        errors[correct] = np.abs(out["grad"][interior] - A).max() / np.abs(A).max()
    assert errors[True] < 1e-12
    if solid:
        assert errors[False] > 5e-3


@pytest.mark.parametrize("dim, side", [(2, 14), (3, 8)])
def test_pair_terms_stay_antisymmetric_on_a_disordered_set(dim, side):
    """Disordered positions, random velocities, stresses and densities: with the
    correction total momentum and total energy rates vanish to round-off."""
    rng = np.random.default_rng(3)
    x = _lattice(dim, side, jitter=0.3)
    n = len(x)
    v = rng.normal(0.0, 1.0, (n, dim))
    rho = rng.uniform(0.8, 1.2, n)
    sig = rng.normal(0.0, 1.0, (n, dim, dim))
    sig = 0.5 * (sig + sig.transpose(0, 2, 1))
    out, m, L = _rates(x, v, sig, np.zeros(n), True, rho)
    assert np.abs(L - np.eye(dim)).max() > 0.05  # the correction really acts
    force = m[:, None] * out["dv"]
    assert np.abs(force.sum(axis=0)).max() <= 1e-13 * np.abs(force).sum()
    power = m * (np.einsum("ia,ia->i", v, out["dv"]) + out["de"])
    scale = np.abs(m * np.einsum("ia,ia->i", v, out["dv"])).sum()
    assert abs(power.sum()) <= 1e-13 * scale


def test_inverse_is_exact_above_the_floor_and_floored_below():
    rng = np.random.default_rng(5)
    for _ in range(200):
        angle = rng.uniform(0.0, np.pi)
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        lam = rng.uniform(0.0, 2.0, 2) * rng.choice([1.0, 1e-9], 2)
        M = rot @ np.diag(lam) @ rot.T
        lxx, lxy, lyy = _inverse_2x2(M[0, 0], M[0, 1], M[1, 1])
        got = np.array([[lxx, lxy], [lxy, lyy]])
        expected = rot @ np.diag(1.0 / np.maximum(lam, EIGEN_FLOOR)) @ rot.T
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
        if lam.min() >= EIGEN_FLOOR:
            np.testing.assert_allclose(got, np.linalg.inv(M), rtol=1e-12)


def test_3d_inverse_is_exact_above_the_floor_and_floored_below():
    rng = np.random.default_rng(6)
    for _ in range(100):
        rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        lam = rng.uniform(0.0, 2.0, 3) * rng.choice([1.0, 1e-9], 3)
        M = rot @ np.diag(lam) @ rot.T
        got = M.copy()
        _floored_inverse(got)
        expected = rot @ np.diag(1.0 / np.maximum(lam, EIGEN_FLOOR)) @ rot.T
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)


def test_free_surface_correction_is_bounded():
    """The end particles of a 1D line have half a kernel: corrected about twice, never
    beyond 1 / EIGEN_FLOOR."""
    x = _lattice(1, 30)
    _, _, L = _rates(x, np.zeros_like(x), None, np.zeros(len(x)), True)
    end = L[[0, -1], 0, 0]
    assert np.all((end > 1.5) & (end <= 1.0 / EIGEN_FLOOR))
    assert np.isclose(L[15, 0, 0], L[16, 0, 0]) and abs(L[15, 0, 0] - 1.0) < 0.05


@pytest.mark.slow
def test_1d_hydro_converges_at_first_order_with_the_correction():
    """The issue's targets at h = 1.5 spacings: L1 order at least 0.9 over five
    resolutions; at the finest, the shock speed within 0.3 % and the plateau within 0.5 %
    of the impedance match (without the correction the shock runs 1.1 % slow)."""
    base = yaml.safe_load((STUDIES / "planar_al_al.yaml").read_text())
    base["gradient_correction"] = True
    spacings = [0.02, 0.01, 0.005, 0.0025, 0.00125]
    errors = []
    for dx in spacings:
        data = copy.deepcopy(base)
        data["particles"]["spacing"] = dx
        if dx != spacings[-1]:
            data["output"] = {"history": {"interval": 1.0e-6}}
        tree = sphstudy.run(sphstudy.parse_spec(data))
        errors.append(tree.attrs["error_l1"])
    order, _ = fit_power(np.array(spacings), np.array(errors))
    assert order >= 0.9
    spec = sphstudy.parse_spec(data)
    eos = spec.materials.eos["al"]
    hugoniot = exact.Hugoniot(eos.solid_density, eos.c0, eos.s)
    ex = exact.impedance_match(hugoniot, hugoniot, spec.regions["flyer"].velocity[0])
    snap = tree["snapshots"].ds
    times, fronts = [], []
    for k in range(1, snap.sizes["time"]):
        x, p = measure.profile(snap.position.values[k][:, 0], snap.pressure.values[k],
                               snap.region.values == 1)
        fronts.append(measure.leading_front(x, p, 0.5 * ex.pressure))
        times.append(float(snap.time[k]))
    assert measure.front_speed(times, fronts) == pytest.approx(ex.shock_speed_target, rel=3e-3)
    xi, xs = ex.u * times[-1], ex.shock_speed_target * times[-1]
    plateau = measure.plateau(x, p, xi + 0.25 * (xs - xi), xi + 0.75 * (xs - xi))
    assert plateau == pytest.approx(ex.pressure, rel=5e-3)
