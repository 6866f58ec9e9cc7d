"""Tests of the Mie-Grueneisen / linear Us-Up equation of state (docs/model.md section 3).

Every expected value is computed here from the formulas of the model, never taken from
the solver: P_H = rho0 c0^2 eta / (1 - s eta)^2, e_H = P_H eta / (2 rho0) in compression,
P = P_H + rho0 Gamma (e - e_H), Gamma = gamma0 + gamma1 eta, clipped at pmin, and
c^2 = dP/drho|_e + (P/rho^2) dP/de|_rho, the slope of P along an isentrope.
"""

from __future__ import annotations


import numpy as np
import pytest

from solver.eos import CSQ_FLOOR, ETA_LIMIT, evaluate_eos, linear_us_up
from solver.materials import material_row

NO_DAMAGE = np.zeros(0)  # no failure model: damage has no rows

# name: (rho0, c0, s, gamma0); CGS
MATERIALS = {
    "al": (2.703, 5.24e5, 1.40, 1.97),
    "fe": (7.85, 3.574e5, 1.92, 1.8),
}
NO_CLIP = -1.0e30


def row_of(name, gamma1=0.0, pmin=NO_CLIP):
    rho0, c0, s, g0 = MATERIALS[name]
    return material_row(rho0=rho0, c0=c0, s=s, gamma0=g0, gamma1=gamma1, pmin=pmin)


def hugoniot(name, rho):
    """(P_H, e_H) of the model, computed independently of the solver."""
    rho0, c0, s, _ = MATERIALS[name]
    eta = 1.0 - rho0 / rho
    if eta > 0.0:
        ph = rho0 * c0 * c0 * eta / (1.0 - s * eta) ** 2
        return ph, ph * eta / (2.0 * rho0)
    return rho0 * c0 * c0 * eta, 0.0


def guard_density(name):
    rho0, _, s, _ = MATERIALS[name]
    return rho0 / (1.0 - ETA_LIMIT / s)


CASES = [(m, g1) for m in MATERIALS for g1 in (0.0, 0.6, -0.9)]


@pytest.mark.parametrize("name,gamma1", CASES)
def test_on_the_hugoniot(name, gamma1):
    rho0 = MATERIALS[name][0]
    row = row_of(name, gamma1)
    for eta in (1e-4, 0.02, 0.1, 0.25, 0.4):
        rho = rho0 / (1.0 - eta)
        ph, eh = hugoniot(name, rho)
        p, csq, limited = linear_us_up(rho, eh, row)
        assert not limited
        # on the Hugoniot the thermal term vanishes, whatever Gamma
        assert p == pytest.approx(ph, rel=1e-12)
        assert csq > 0.0


@pytest.mark.parametrize("name,gamma1", CASES)
def test_off_the_hugoniot_thermal_term(name, gamma1):
    rho0, c0, _, g0 = MATERIALS[name]
    row = row_of(name, gamma1)
    for eta, de in ((0.1, 3e9), (0.3, -2e10), (-0.2, 5e9), (-0.05, 1e11)):
        rho = rho0 / (1.0 - eta)
        ph, eh = hugoniot(name, rho)
        e = eh + de
        expected = ph + rho0 * (g0 + gamma1 * eta) * (e - eh)
        p, _, _ = linear_us_up(rho, e, row)
        # cancellation between P_H and the thermal term costs digits near P = 0
        assert p == pytest.approx(expected, rel=1e-12, abs=1e-13 * abs(ph))


def test_reference_state():
    for name, (rho0, c0, _, _) in MATERIALS.items():
        p, csq, limited = linear_us_up(rho0, 0.0, row_of(name, 0.4))
        assert p == 0.0
        assert csq == pytest.approx(c0 * c0, rel=1e-14)
        assert not limited


def _isentrope_slope_fd(rho, e, row, rel):
    """Central difference of P along the isentrope tangent de = P / rho^2 drho."""
    p0, _, _ = linear_us_up(rho, e, row)
    d = rel * rho
    de = p0 / (rho * rho) * d
    pp, _, _ = linear_us_up(rho + d, e + de, row)
    pm, _, _ = linear_us_up(rho - d, e - de, row)
    return (pp - pm) / (2.0 * d)


@pytest.mark.parametrize("name,gamma1", CASES)
def test_sound_speed_is_isentropic_slope(name, gamma1):
    rho0, c0, _, _ = MATERIALS[name]
    row = row_of(name, gamma1)
    checked = 0
    for eta in (-0.3, -0.1, -0.01, 0.01, 0.05, 0.15, 0.3, 0.45):
        rho = rho0 / (1.0 - eta)
        _, eh = hugoniot(name, rho)
        for e in (eh + 2e9, eh + 4e10, 1e10, 3e11):
            p, csq, limited = linear_us_up(rho, e, row)
            assert not limited
            if csq <= CSQ_FLOOR * c0 * c0 * 10:
                continue  # floored sound speed is not a slope
            fd = _isentrope_slope_fd(rho, e, row, 1e-5)
            # truncation (1e-5)^2 relative; round-off eps |P| / (1e-5 rho c^2)
            tol = 1e-6 * abs(csq) + 1e-10 * abs(p) / rho
            assert abs(fd - csq) <= tol, (eta, e, p, csq, fd)
            checked += 1
    assert checked >= 28


def test_pmin_clipping():
    pmin = -2.0e10
    for name, (rho0, c0, s, g0) in MATERIALS.items():
        row = row_of(name, 0.3, pmin=pmin)
        for ratio in (0.9, 0.5, 0.1):
            rho = ratio * rho0
            eta = 1.0 - rho0 / rho
            unclipped = rho0 * c0 * c0 * eta + rho0 * (g0 + 0.3 * eta) * 1e9
            assert unclipped < pmin  # the state really is in strong tension
            p, csq, limited = linear_us_up(rho, 1e9, row)
            assert p == pmin
            assert np.isfinite(csq) and csq > 0.0
            assert not limited
        # a mild tension above pmin is not clipped
        rho = 0.9999 * rho0
        p, _, _ = linear_us_up(rho, 0.0, row)
        assert pmin < p < 0.0
        assert p == pytest.approx(rho0 * c0 * c0 * (1.0 - rho0 / rho), rel=1e-12)


@pytest.mark.parametrize("name", list(MATERIALS))
def test_singularity_guard(name):
    rho0, c0, s, _ = MATERIALS[name]
    row = row_of(name, 0.5)
    rho_sing = rho0 / (1.0 - 1.0 / s)  # s eta = 1
    for rho in (rho_sing * (1 - 1e-12), rho_sing, rho_sing * 1.01, 10.0 * rho0, 1e3 * rho0):
        for e in (0.0, 1e10, 1e14):
            p, csq, limited = linear_us_up(rho, e, row)
            assert limited
            assert np.isfinite(p) and np.isfinite(csq) and csq > 0.0
    rg = guard_density(name)
    # just below the guard: not limited; just above: limited, and P is continuous
    p_below, _, lim_below = linear_us_up(rg * (1.0 - 1e-9), 0.0, row)
    p_above, _, lim_above = linear_us_up(rg * (1.0 + 1e-9), 0.0, row)
    assert not lim_below and lim_above
    assert p_above == pytest.approx(p_below, rel=1e-6)
    # P is monotone non-decreasing on the Hugoniot up to the guard ...
    rhos = np.linspace(rho0, rg * (1.0 - 1e-12), 4001)
    ps = []
    for rho in rhos:
        ph, eh = hugoniot(name, rho)
        p, _, limited = linear_us_up(rho, eh, row)
        assert not limited
        ps.append(p)
    ps = np.array(ps)
    assert np.all(np.diff(ps) >= 0.0)
    assert ps[-1] > 1e3 * rho0 * c0 * c0  # the guard sits far up the Hugoniot
    # ... and does not fall beyond it at the energy of the guard state
    _, eh_guard = hugoniot(name, rg)
    beyond = np.array([linear_us_up(r, eh_guard, row)[0] for r in np.linspace(rg, 20 * rho0, 50)])
    assert np.all(np.isfinite(beyond))
    assert np.all(np.diff(beyond) >= -1e-12 * abs(beyond).max())


def _isentrope(name, row, rho_end, n):
    """P along the isentrope through (rho0, e = 0), integrated with RK4 in rho."""
    rho0 = MATERIALS[name][0]
    rhos = np.linspace(rho0, rho_end, n)
    e = 0.0
    ps = []
    f = lambda r, en: linear_us_up(r, en, row)[0] / (r * r)  # noqa: E731
    for k, r in enumerate(rhos):
        ps.append(linear_us_up(r, e, row)[0])
        if k + 1 < n:
            d = rhos[k + 1] - r
            k1 = f(r, e)
            k2 = f(r + 0.5 * d, e + 0.5 * d * k1)
            k3 = f(r + 0.5 * d, e + 0.5 * d * k2)
            k4 = f(r + d, e + d * k3)
            e += d / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return rhos, np.array(ps)


@pytest.mark.parametrize("name,gamma1", CASES)
def test_isentrope_monotone_up_to_guard(name, gamma1):
    """With the usual thermal term rho0 Gamma (e - e_H) P rises along the isentrope up to
    the guard (3.41 rho0 for Al). Under the earlier Gamma rho (e - e_H) aluminium's
    isentrope turned over at 1.87 rho0 and went negative beyond 2.19 rho0."""
    row = row_of(name, gamma1)
    rhos, ps = _isentrope(name, row, guard_density(name) * (1 - 1e-12), 1500)
    assert np.all(np.diff(ps) > 0.0)


def test_evaluate_eos_arrays_and_limited_count():
    table = np.vstack([row_of("al", 0.2, pmin=-1e10), row_of("fe", 0.0, pmin=-2e10)])
    rng = np.random.default_rng(7)
    n = 257
    mat = rng.integers(0, 2, n).astype(np.int64)
    rho0 = table[mat, 0]
    ratio = rng.uniform(0.6, 1.6, n)
    over = rng.random(n) < 0.2  # beyond the guard
    ratio[over] = rng.uniform(3.5, 12.0, over.sum())
    rho = ratio * rho0
    e = rng.uniform(0.0, 1e10, n)
    p = np.full(n, np.nan)
    csq = np.full(n, np.nan)
    nlim = evaluate_eos(rho, e, mat, table, p, csq, NO_DAMAGE)
    expected = []
    for i in range(n):
        pi, ci, li = linear_us_up(rho[i], e[i], table[mat[i]])
        assert p[i] == pi and csq[i] == ci
        expected.append(li)
    s = table[mat, 2]
    eta = 1.0 - rho0 / rho
    assert nlim == int(np.sum(s * eta > ETA_LIMIT)) == sum(expected)
    assert nlim == int(over.sum())  # both guards (3.41 and 2.06 rho0) lie below 3.5 rho0
    assert np.all(np.isfinite(p)) and np.all(csq > 0.0)
    # an empty call is fine
    assert evaluate_eos(rho[:0], e[:0], mat[:0], table, p[:0], csq[:0], NO_DAMAGE) == 0
