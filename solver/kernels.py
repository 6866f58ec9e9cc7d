"""Smoothing kernels W(r, h) and their radial derivatives, in 1, 2 and 3 dimensions.

Each kernel is a pair of numba functions: ``w(r, h, dim)`` and ``dw(r, h, dim)`` = dW/dr.
Kernels are selected by an integer code so that one compiled pair loop serves every scene
(the code is the same for every pair, so the branch is always predicted). The support
radius is ``SUPPORT * h`` for all kernels, q = r / h in [0, 2].

* ``CUBIC_SPLINE``: the M4 B-spline (Monaghan & Lattanzio 1985), docs/model.md's default.
* ``WENDLAND_C2``, ``WENDLAND_C4``: Wendland (1995) functions as scaled by Dehnen & Aly
  (2012) to support 2h; in 1D the C2 and C4 functions of one dimension. Their Fourier
  transforms are positive, so they do not suffer the pairing instability of the cubic
  spline at large neighbour counts.
"""

import numpy as np
from numba import njit

CUBIC_SPLINE = 0
WENDLAND_C2 = 1
WENDLAND_C4 = 2
KERNEL_CODES = {"cubic_spline": CUBIC_SPLINE, "wendland_c2": WENDLAND_C2,
                "wendland_c4": WENDLAND_C4}
SUPPORT = 2.0


@njit(cache=True, inline="always")
def _cubic_sigma(ih, dim):
    """Normalisation of the M4 spline from 1/h: 2/(3h), 10/(7 pi h^2), 1/(pi h^3)."""
    if dim == 1:
        return (2.0 / 3.0) * ih
    if dim == 2:
        return (10.0 / (7.0 * np.pi)) * ih * ih
    return ih * ih * ih / np.pi


@njit(cache=True, inline="always")
def cubic_wq(q, ih, dim):
    """Cubic B-spline (Monaghan & Lattanzio 1985) at q = r/h, given 1/h; support q < 2."""
    s = _cubic_sigma(ih, dim)
    if q < 1.0:
        return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return s * 0.25 * t * t * t
    return 0.0


@njit(cache=True, inline="always")
def cubic_dwq(q, ih, dim):
    """dW/dr of the cubic B-spline at q = r/h, given 1/h."""
    s = _cubic_sigma(ih, dim) * ih
    if q < 1.0:
        return s * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * s * t * t
    return 0.0


@njit(cache=True, inline="always")
def cubic_w(r, h, dim):
    """Cubic B-spline W(r, h), support 2h."""
    return cubic_wq(r / h, 1.0 / h, dim)


@njit(cache=True, inline="always")
def cubic_dw(r, h, dim):
    """dW/dr of the cubic B-spline."""
    return cubic_dwq(r / h, 1.0 / h, dim)


@njit(cache=True, inline="always")
def _wendland_sigma(c4, ih, dim):
    """Normalisations: C2 5/(8h), 7/(4 pi h^2), 21/(16 pi h^3); C4 3/(4h), 9/(4 pi h^2),
    495/(256 pi h^3)."""
    if dim == 1:
        return (0.75 if c4 else 0.625) * ih
    if dim == 2:
        return ((9.0 if c4 else 7.0) / (4.0 * np.pi)) * ih * ih
    return ((495.0 / 256.0 if c4 else 21.0 / 16.0) / np.pi) * ih * ih * ih


@njit(cache=True, inline="always")
def wendland_wq(c4, q, ih, dim):
    """Wendland C2 (``c4`` False) or C4 kernel at q = r/h, given 1/h; support q < 2."""
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    s = _wendland_sigma(c4, ih, dim)
    if dim == 1:
        if c4:
            return s * t**5 * (2.0 * q * q + 2.5 * q + 1.0)
        return s * t**3 * (1.5 * q + 1.0)
    if c4:
        return s * t**6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)
    return s * t**4 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def wendland_dwq(c4, q, ih, dim):
    """dW/dr of the Wendland C2 or C4 kernel at q = r/h, given 1/h."""
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    s = _wendland_sigma(c4, ih, dim) * ih
    if dim == 1:
        if c4:
            return -3.5 * s * q * t**4 * (1.0 + 2.0 * q)
        return -3.0 * s * q * t * t
    if c4:
        return -(14.0 / 3.0) * s * q * t**5 * (1.0 + 2.5 * q)
    return -5.0 * s * q * t**3


@njit(cache=True, inline="always")
def kernel_wq(code, q, ih, dim):
    """W of the kernel selected by ``code`` at q = r/h, given 1/h (what pair loops call:
    one division per pair for 1/h, none in the kernel)."""
    if code == CUBIC_SPLINE:
        return cubic_wq(q, ih, dim)
    return wendland_wq(code == WENDLAND_C4, q, ih, dim)


@njit(cache=True, inline="always")
def kernel_dwq(code, q, ih, dim):
    """dW/dr of the kernel selected by ``code`` at q = r/h, given 1/h."""
    if code == CUBIC_SPLINE:
        return cubic_dwq(q, ih, dim)
    return wendland_dwq(code == WENDLAND_C4, q, ih, dim)


@njit(cache=True, inline="always")
def kernel_w(code, r, h, dim):
    """W(r, h) of the kernel selected by ``code``."""
    return kernel_wq(code, r / h, 1.0 / h, dim)


@njit(cache=True, inline="always")
def kernel_dw(code, r, h, dim):
    """dW/dr of the kernel selected by ``code``."""
    return kernel_dwq(code, r / h, 1.0 / h, dim)
