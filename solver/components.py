"""A particle's vectors and symmetric tensors as tuples of scalars, padded to three
dimensions with zeros.

The pair loops hold every vector and tensor in scalars (registers), so that they
allocate nothing; these loads give them one expression for 1, 2 and 3 dimensions. The
loops use the padded zeros in no arithmetic (``0 * a`` is not 0 for every a, so LLVM
could not drop it): every z term sits under a test of the dimension, a compile-time
constant, so 1D and 2D machine code holds none of them.
"""

from numba import njit


@njit(cache=True, inline="always")
def vector(a, i, dim):
    """``(a[i, 0], a[i, 1], a[i, 2])`` of an (N, dim) array, 0 beyond ``dim``."""
    if dim == 1:
        return a[i, 0], 0.0, 0.0
    if dim == 2:
        return a[i, 0], a[i, 1], 0.0
    return a[i, 0], a[i, 1], a[i, 2]


@njit(cache=True, inline="always")
def symmetric(a, i, dim):
    """``(xx, xy, xz, yy, yz, zz)`` of the symmetric (N, dim, dim) array ``a`` at row i,
    0 beyond ``dim``."""
    xx = a[i, 0, 0]
    if dim == 1:
        return xx, 0.0, 0.0, 0.0, 0.0, 0.0
    if dim == 2:
        return xx, a[i, 0, 1], 0.0, a[i, 1, 1], 0.0, 0.0
    return xx, a[i, 0, 1], a[i, 0, 2], a[i, 1, 1], a[i, 1, 2], a[i, 2, 2]


@njit(cache=True, inline="always")
def difference(xi, yi, zi, a, j, dim):
    """``(xi, yi, zi)`` minus row j of the (N, dim) array ``a``; z is computed only in 3D
    (0 below: padding with zeros would keep the z arithmetic in 1D and 2D code, since
    ``0 * a`` is not 0 for every a)."""
    xj, yj, zj = vector(a, j, dim)
    dz = zi - zj if dim > 2 else 0.0
    return xi - xj, yi - yj, dz


@njit(cache=True, inline="always")
def dot(ax, ay, az, bx, by, bz, dim):
    """``a . b`` of two padded vectors; the z terms only in 3D."""
    total = ax * bx + ay * by
    if dim > 2:
        total += az * bz
    return total
