"""Artificial stress against the tensile instability (Monaghan 2000; Gray, Monaghan &
Swift 2001).

Where a particle's stress is tensile, a repulsive term ``R_i`` is built in the principal
frame of ``sigma_i``: ``R'^aa = -epsilon sigma'^aa / rho^2`` for a positive (tensile)
principal stress, 0 otherwise, then rotated back. The pair loop adds
``f_ij^n (R_i + R_j)`` to the stress term of the momentum sum, with
``f_ij = W(r_ij, h_ij) / W(dp, h_ij)`` and ``dp = h_ij / h_inp`` the particle spacing the
smoothing length implies, and adds the matching work to the energy sum, so total energy
stays conserved. In 2D plane strain only the in-plane principal stresses enter; in 3D the
frame is that of the full tensor (``numpy.linalg.eigh``).

A scene without artificial stress allocates no ``R`` (zero rows) and skips the term.
"""

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _repulsion(sigma, rho2, eps):
    return -eps * sigma / rho2 if sigma > 0.0 else 0.0


@njit(cache=True)
def _principal_3d(p, S, i, solid, rho2, eps, out):
    """``out`` = the repulsion of ``sigma = -p I + S_i`` built in its principal frame."""
    sigma = np.zeros((3, 3))
    for a in range(3):
        if solid:
            for b in range(3):
                sigma[a, b] = S[i, a, b]
        sigma[a, a] -= p
    lam, vec = np.linalg.eigh(sigma)
    for a in range(3):
        for b in range(a, 3):
            acc = 0.0
            for k in range(3):
                acc += vec[a, k] * vec[b, k] * _repulsion(lam[k], rho2, eps)
            out[a, b] = acc
            out[b, a] = acc


@njit(cache=True, parallel=True)
def artificial_stress(p, S, rho, eps, R):
    """Fill ``R`` (N, dim, dim) from ``sigma = -P I + S`` (``S`` with zero rows: a fluid)."""
    n, dim = R.shape[0], R.shape[1]
    solid = S.shape[0] == n
    for i in prange(n):
        rho2 = rho[i] * rho[i]
        a = -p[i] + (S[i, 0, 0] if solid else 0.0)
        if dim == 1:
            R[i, 0, 0] = _repulsion(a, rho2, eps)
            continue
        if dim == 3:
            _principal_3d(p[i], S, i, solid, rho2, eps, R[i])
            continue
        b = S[i, 0, 1] if solid else 0.0
        c = -p[i] + (S[i, 1, 1] if solid else 0.0)
        mean = 0.5 * (a + c)
        half = 0.5 * (a - c)
        rad = np.sqrt(half * half + b * b)
        r1 = _repulsion(mean + rad, rho2, eps)
        r2 = _repulsion(mean - rad, rho2, eps)
        if rad == 0.0:  # isotropic: every direction is principal
            R[i, 0, 0] = R[i, 1, 1] = r1
            R[i, 0, 1] = R[i, 1, 0] = 0.0
            continue
        # the projector on the first principal direction, (sigma - l2 I) / (l1 - l2)
        pxx = (half + rad) / (2.0 * rad)
        pxy = b / (2.0 * rad)
        R[i, 0, 0] = r2 + (r1 - r2) * pxx
        R[i, 1, 1] = r1 - (r1 - r2) * pxx
        R[i, 0, 1] = (r1 - r2) * pxy
        R[i, 1, 0] = R[i, 0, 1]
