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
from .components import difference, dot, vector
from .neighbours import row_range, rows_around, search_radius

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


@njit(cache=True)
def _floored_inverse(M):
    """The inverse of the symmetric 3 x 3 ``M`` (in place), its eigenvalues floored."""
    w, vec = np.linalg.eigh(M)
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for k in range(3):
                acc += vec[a, k] * vec[b, k] / max(w[k], EIGEN_FLOOR)
            M[a, b] = acc


@njit(cache=True, parallel=True)
def correction_matrices(x, m, rho, h, kernel, lo, size, nc, start, order, hnear, L):
    """Fill ``L`` (N, dim, dim) with each particle's correction ``M_i^-1``. The inputs are
    in cell order, as ``forces.pair_rates`` takes them, and so is ``L``; the pairs are
    those of the pair loop (``j != i`` within ``2 h_ij``)."""
    for i in prange(x.shape[0]):  # i as int64: a prange index is unsigned in the loop
        _correction_one(np.int64(i), x, m, rho, h, kernel, lo, size, nc, start, hnear, L)


@njit(cache=True)
def _correction_one(i, x, m, rho, h, kernel, lo, size, nc, start, hnear, L):
    """Particle i's row of ``correction_matrices``: a function of its own, so that the
    parallel loop stays small (numba's parfor passes take compile time by the size of
    the loop's body)."""
    dim = len(nc)
    ui = np.uint64(i)
    xi, yi, zi = vector(x, i, dim)
    hi = h[i]
    mxx = mxy = myy = mxz = myz = mzz = 0.0
    reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
    block = rows_around(yi, zi, reach, lo, size, nc)
    for row in range(block[2]):
        first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
        for j in range(np.uint64(first), np.uint64(end)):
            if j == ui:
                continue
            dx, dy, dz = difference(xi, yi, zi, x, j, dim)
            r2 = dot(dx, dy, dz, dx, dy, dz, dim)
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
            if dim > 2:
                mxz += f * dx * dz
                myz += f * dy * dz
                mzz += f * dz * dz
    if dim == 1:
        L[i, 0, 0] = 1.0 / max(mxx, EIGEN_FLOOR)
    elif dim == 2:
        lxx, lxy, lyy = _inverse_2x2(mxx, mxy, myy)
        L[i, 0, 0] = lxx
        L[i, 0, 1] = lxy
        L[i, 1, 0] = lxy
        L[i, 1, 1] = lyy
    else:
        M = np.array([[mxx, mxy, mxz], [mxy, myy, myz], [mxz, myz, mzz]])
        _floored_inverse(M)  # 3D only: the one allocation, for eigh
        L[i, :, :] = M
