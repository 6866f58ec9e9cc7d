"""Kernel-gradient correction, in the symmetrised pair form that keeps momentum exact
(docs/model.md section 2, option ``gradient_correction``).

The discrete first moment of the kernel gradient,
``M_i^ab = sum_j (m_j / rho_j) (x_j - x_i)^a dW_ij/dx_i^b``, is the identity for an exact
gradient; the cubic spline at h = 1.5 spacings gives 0.988, and that deficit is a floor
under the error that refinement at fixed h/dx never removes. ``L_i = M_i^-1`` is the
correction of Randles & Libersky (1996) and Bonet & Lok (1999). Applied to i alone it
breaks the antisymmetry of the pair force; the pair loop therefore uses
``G_ij = (L_i + L_j) / 2 grad_i W_ij``, for which ``G_ji = -G_ij``: every pair sum keeps
conserving momentum and energy, and on a uniform lattice ``G_ij = L grad_i W_ij`` is the
full correction.

Where M is nearly singular (a particle with few or collinear neighbours, a fragment
flung away) the inverse is taken on M's eigenvalues held at ``EIGEN_FLOOR`` or above, so
that no gradient is magnified more than ``1 / EIGEN_FLOOR`` times. A free surface's
half kernel (eigenvalue about 0.5 across it) is still corrected in full.
"""

import numpy as np
from numba import njit, prange

from .kernels import SUPPORT, kernel_dwq
from .neighbours import col_span, row_span, search_radius

#: Smallest eigenvalue of M that is inverted as it is (docs/choices.md, "Gradient correction").
EIGEN_FLOOR = 0.25


@njit(cache=True, inline="always")
def _inverse_2x2(mxx, mxy, myy):
    """(Lxx, Lxy, Lyy): the inverse of the symmetric M, its eigenvalues floored."""
    half_trace = 0.5 * (mxx + myy)
    radius = np.sqrt(0.25 * (mxx - myy) ** 2 + mxy * mxy)
    big = half_trace + radius
    small = half_trace - radius
    if small >= EIGEN_FLOOR:
        det = mxx * myy - mxy * mxy
        return myy / det, -mxy / det, mxx / det
    theta = 0.5 * np.arctan2(2.0 * mxy, mxx - myy)  # direction of the larger eigenvalue
    c = np.cos(theta)
    s = np.sin(theta)
    fb = 1.0 / max(big, EIGEN_FLOOR)
    fs = 1.0 / max(small, EIGEN_FLOOR)
    return fb * c * c + fs * s * s, (fb - fs) * c * s, fb * s * s + fs * c * c


@njit(cache=True, parallel=True)
def correction_matrices(x, m, rho, h, kernel, lo, size, ncx, ncy, start, order, hnear, L):
    """Fill ``L`` (N, dim, dim) with each particle's correction ``M_i^-1``. The inputs are
    in cell order, as ``forces.pair_rates`` takes them, and so is ``L``; the pairs are
    those of the pair loop (``j != i`` within ``2 h_ij``)."""
    n, dim = x.shape
    two_d = dim > 1
    for i in prange(n):
        ui = np.uint64(i)
        xi = x[i, 0]
        yi = x[i, 1] if two_d else 0.0
        hi = h[i]
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        reach = search_radius(xi, yi, hi, lo, size, ncx, ncy, hnear)
        ky0, ky1 = row_span(yi, reach, lo, size, ncy)
        for ky in range(ky0, ky1 + 1):
            kx0, kx1 = col_span(ky, xi, yi, reach, lo, size, ncx, ncy)
            row = ky * ncx
            for j in range(np.uint64(start[row + kx0]), np.uint64(start[row + kx1 + 1])):
                if j == ui:
                    continue
                dx = xi - x[j, 0]
                dy = yi - x[j, 1] if two_d else 0.0
                r2 = dx * dx + dy * dy
                hij = 0.5 * (hi + h[j])
                rs = SUPPORT * hij
                if r2 >= rs * rs or r2 == 0.0:
                    continue
                r = np.sqrt(r2)
                ih = 1.0 / hij
                # (x_j - x_i)^a dW/dx_i^b = -dx^a (dW/dr / r) dx^b
                f = -(m[j] / rho[j]) * kernel_dwq(kernel, r * ih, ih, dim) / r
                mxx += f * dx * dx
                mxy += f * dx * dy
                myy += f * dy * dy
        if two_d:
            lxx, lxy, lyy = _inverse_2x2(mxx, mxy, myy)
            L[i, 0, 0] = lxx
            L[i, 0, 1] = lxy
            L[i, 1, 0] = lxy
            L[i, 1, 1] = lyy
        else:
            L[i, 0, 0] = 1.0 / max(mxx, EIGEN_FLOOR)
