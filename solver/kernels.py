"""Smoothing kernels W(r, h) and their radial derivatives, in 1, 2 and 3 dimensions.

Each kernel is a pair of numba functions: ``w(r, h, dim)`` and ``dw(r, h, dim)`` = dW/dr.
Kernels are selected by an integer code (``CUBIC_SPLINE``) so that a single compiled pair
loop serves every scene. The support radius is ``SUPPORT * h`` for all kernels.
"""

import numpy as np
from numba import njit

CUBIC_SPLINE = 0
KERNEL_CODES = {"cubic_spline": CUBIC_SPLINE}
SUPPORT = 2.0


@njit(cache=True, inline="always")
def _cubic_sigma(h, dim):
    """Normalisation of the M4 spline: 2/(3h), 10/(7 pi h^2), 1/(pi h^3)."""
    if dim == 1:
        return 2.0 / (3.0 * h)
    if dim == 2:
        return 10.0 / (7.0 * np.pi * h * h)
    return 1.0 / (np.pi * h * h * h)


@njit(cache=True, inline="always")
def cubic_w(r, h, dim):
    """Cubic B-spline (Monaghan & Lattanzio 1985), support 2h."""
    q = r / h
    s = _cubic_sigma(h, dim)
    if q < 1.0:
        return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return s * 0.25 * t * t * t
    return 0.0


@njit(cache=True, inline="always")
def cubic_dw(r, h, dim):
    """dW/dr of the cubic B-spline."""
    q = r / h
    s = _cubic_sigma(h, dim) / h
    if q < 1.0:
        return s * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * s * t * t
    return 0.0


@njit(cache=True, inline="always")
def kernel_w(code, r, h, dim):
    """W(r, h) of the kernel selected by ``code``."""
    return cubic_w(r, h, dim)


@njit(cache=True, inline="always")
def kernel_dw(code, r, h, dim):
    """dW/dr of the kernel selected by ``code``."""
    return cubic_dw(r, h, dim)
