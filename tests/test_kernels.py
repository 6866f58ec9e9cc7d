"""Tests of the kernels (docs/model.md section 2): the cubic B-spline and the Wendland C2 and
C4 options: normalisation, derivative, support and continuity.

The kernel is a piecewise cubic in q = r/h with breaks at q = 1 and q = 2, so its moments
are integrated piece by piece with Gauss-Legendre quadrature; with 16 nodes per piece the
rule is exact for the polynomials involved (degree <= 5) and the only error is round-off.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.kernels import (CUBIC_SPLINE, SUPPORT, WENDLAND_C2, WENDLAND_C4, cubic_dw, cubic_w,
                            kernel_dw, kernel_w)

H_VALUES = (0.37, 1.0, 2.5)
NODES, WEIGHTS = np.polynomial.legendre.leggauss(16)


def _w(r, h, dim):
    return np.array([cubic_w(float(ri), h, dim) for ri in np.atleast_1d(r)])


def _dw(r, h, dim):
    return np.array([cubic_dw(float(ri), h, dim) for ri in np.atleast_1d(r)])


def _radial_integral(h, dim):
    """Integral of W over all of R^dim, by pieces [0, h] and [h, 2h] in r."""
    total = 0.0
    for a, b in ((0.0, h), (h, 2.0 * h)):
        r = 0.5 * (b - a) * NODES + 0.5 * (a + b)
        w = _w(r, h, dim)
        if dim == 1:
            measure = 2.0 * np.ones_like(r)  # both sides of the origin
        elif dim == 2:
            measure = 2.0 * math.pi * r
        else:
            measure = 4.0 * math.pi * r * r
        total += 0.5 * (b - a) * np.sum(WEIGHTS * measure * w)
    return total


def test_support_is_two_h():
    assert SUPPORT == 2.0


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("h", H_VALUES)
def test_normalisation(dim, h):
    assert _radial_integral(h, dim) == pytest.approx(1.0, abs=1e-6, rel=0)
    # the quadrature is exact, so the normalisation holds to round-off
    assert abs(_radial_integral(h, dim) - 1.0) < 1e-12


@pytest.mark.parametrize("dim", [1, 2])
def test_normalisation_on_fine_grid(dim):
    """Independent of the quadrature rule: a fine midpoint sum agrees to 1e-6."""
    h = 0.8
    n = 200_000
    dr = 2.0 * h / n
    r = (np.arange(n) + 0.5) * dr
    q = r / h
    # the kernel is evaluated through the solver; the grid only supplies the measure
    w = _w(r[:: n // 2000], h, dim)  # spot check that the vectorised form below is the solver's
    sigma = 2.0 / (3.0 * h) if dim == 1 else 10.0 / (7.0 * math.pi * h * h)
    wv = sigma * np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, 0.25 * (2.0 - q) ** 3)
    np.testing.assert_allclose(w, wv[:: n // 2000], rtol=1e-14, atol=0)
    measure = 2.0 if dim == 1 else 2.0 * math.pi * r
    assert np.sum(measure * wv) * dr == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("h", H_VALUES)
def test_derivative_matches_finite_difference(dim, h):
    # q in (0, 2) avoiding the kinks of the second derivative at q = 0, 1, 2 by 0.01
    q = np.concatenate([np.linspace(0.01, 0.99, 60), np.linspace(1.01, 1.99, 60)])
    r = q * h
    d = 1e-5 * h
    fd = (_w(r + d, h, dim) - _w(r - d, h, dim)) / (2.0 * d)
    dw = _dw(r, h, dim)
    # truncation d^2/6 |W'''| with |W'''| <= 4.5 sigma / h^3; round-off ~ eps W / d
    scale = _w(np.array([0.0]), h, dim)[0] / h
    np.testing.assert_allclose(dw, fd, rtol=0, atol=1e-8 * scale)
    assert np.all(dw < 0.0)  # W decreases monotonically on (0, 2h)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_zero_outside_support(dim):
    h = 0.7
    r = h * np.array([2.0, 2.0 + 1e-12, 2.1, 3.0, 10.0, 1e6])
    assert np.all(_w(r, h, dim) == 0.0)
    assert np.all(_dw(r, h, dim) == 0.0)
    # and strictly positive just inside
    assert cubic_w(h * (2.0 - 1e-6), h, dim) > 0.0
    assert cubic_dw(h * (2.0 - 1e-6), h, dim) < 0.0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_continuity_at_breaks(dim):
    h = 1.3
    delta = 1e-9
    w0 = cubic_w(0.0, h, dim)
    dw_scale = w0 / h
    for qb in (1.0, 2.0):
        rl, rr = (qb - delta) * h, (qb + delta) * h
        # |W(q-d) - W(q+d)| <= 2 d h max|W'| (max |W'| = 0.75 sigma / h) plus round-off
        assert abs(cubic_w(rl, h, dim) - cubic_w(rr, h, dim)) <= 2.0 * delta * h * dw_scale + 1e-14 * w0
        # |W''| <= 3 sigma / h^2 on both pieces
        assert abs(cubic_dw(rl, h, dim) - cubic_dw(rr, h, dim)) <= 6.0 * delta * dw_scale + 1e-14 * dw_scale
    # the limits at q = 1: W = sigma / 4, dW/dr = -3 sigma / (4 h)
    assert cubic_w(h, h, dim) == pytest.approx(0.25 * w0, rel=1e-14)
    assert cubic_w(h * (1.0 - 1e-12), h, dim) == pytest.approx(0.25 * w0, rel=1e-10)
    assert cubic_dw(h, h, dim) == pytest.approx(-0.75 * w0 / h, rel=1e-14)
    assert cubic_dw(h * (1.0 - 1e-12), h, dim) == pytest.approx(-0.75 * w0 / h, rel=1e-10)
    # smooth at the origin
    assert cubic_dw(0.0, h, dim) == 0.0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_scaling_with_h(dim):
    """W(r, h) = h^-d W(r/h, 1): the kernel keeps unit mass as h changes."""
    r = np.linspace(0.0, 2.5, 37)
    for h in (0.5, 2.0):
        np.testing.assert_allclose(_w(r * h, h, dim), _w(r, 1.0, dim) / h**dim, rtol=1e-13, atol=0)
        np.testing.assert_allclose(_dw(r * h, h, dim), _dw(r, 1.0, dim) / h ** (dim + 1),
                                   rtol=1e-13, atol=0)


# --- Wendland kernels ----------------------------------------------------------

WENDLAND = (WENDLAND_C2, WENDLAND_C4)


def _kw(code, r, h, dim):
    return np.array([kernel_w(code, float(ri), h, dim) for ri in np.atleast_1d(r)])


def _kdw(code, r, h, dim):
    return np.array([kernel_dw(code, float(ri), h, dim) for ri in np.atleast_1d(r)])


@pytest.mark.parametrize("code", WENDLAND)
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("h", H_VALUES)
def test_wendland_normalisation(code, dim, h):
    # one polynomial piece of degree <= 10 (times r^2): 16 Gauss nodes are exact
    r = h * (NODES + 1.0)
    measure = {1: 2.0 * np.ones_like(r), 2: 2.0 * math.pi * r, 3: 4.0 * math.pi * r * r}[dim]
    assert abs(h * np.sum(WEIGHTS * measure * _kw(code, r, h, dim)) - 1.0) < 1e-12


@pytest.mark.parametrize("code", WENDLAND)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_wendland_derivative_support_and_smoothness(code, dim):
    h = 0.9
    q = np.linspace(0.01, 1.99, 120)
    d = 1e-5 * h
    fd = (_kw(code, q * h + d, h, dim) - _kw(code, q * h - d, h, dim)) / (2.0 * d)
    dw = _kdw(code, q * h, h, dim)
    scale = kernel_w(code, 0.0, h, dim) / h
    np.testing.assert_allclose(dw, fd, rtol=0, atol=1e-8 * scale)
    assert np.all(dw < 0.0)
    assert kernel_dw(code, 0.0, h, dim) == 0.0
    assert np.all(_kw(code, h * np.array([2.0, 2.5, 1e6]), h, dim) == 0.0)
    # C2 or smoother at the support edge (t = 1 - q/2 = 5e-5): W = O(t^3), dW/dr = O(t^2)
    assert kernel_w(code, h * (2.0 - 1e-4), h, dim) < 1e-11 * kernel_w(code, 0.0, h, dim)
    assert abs(kernel_dw(code, h * (2.0 - 1e-4), h, dim)) < 1e-7 * scale


@pytest.mark.parametrize("dim", [1, 2])
def test_cubic_code_is_the_cubic_spline(dim):
    r = np.linspace(0.0, 2.2, 23)
    np.testing.assert_array_equal(_kw(CUBIC_SPLINE, r, 0.7, dim), _w(r, 0.7, dim))
    np.testing.assert_array_equal(_kdw(CUBIC_SPLINE, r, 0.7, dim), _dw(r, 0.7, dim))
