"""Cell-list neighbour search in 1, 2 and 3 dimensions, linear in the number of particles.

Particles are binned into cubic cells of side ``h_max`` by a counting sort, cell
``c = (cz * ncy + cy) * ncx + cx``, so that the cells of one row along x are contiguous
in cell order. Particle i visits the rows that the ball of radius ``h_i + hnear_c``
reaches, each trimmed to the ball's chord (``rows_around``, ``row_range``), ``hnear_c``
being the largest h within two cells (docs/choices.md, "Neighbour search and memory
locality"). A pair loop reads::

    reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
    block = rows_around(yi, zi, reach, lo, size, nc)
    for row in range(block[2]):
        first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
        for k in range(first, end): ...   # k: a position in cell order

``nc``, the cell counts along the axes, is a tuple of ``dim`` integers, so that
``len(nc)`` is the dimension as a compile-time constant: each dimension gets its own
machine code, in which the branches of the other dimensions are folded away (a 2D pair
loop does no arithmetic on z). The grid is capped at a few cells per particle so that a particle flung far away cannot
blow up memory.
"""

import numpy as np
from numba import njit

from .kernels import SUPPORT

MAX_CELLS_PER_PARTICLE = 4
#: Axes of the origin and of the cell counts inside ``_bin``; absent axes have one cell.
AXES = 3


@njit(cache=True, inline="always")
def count(nc, axis):
    """Cells along ``axis``: 1 beyond the dimension (a compile-time choice)."""
    return nc[axis] if axis < len(nc) else 1


@njit(cache=True, inline="always")
def _axis_cell(c, lo, size, n):
    return min(int((c - lo) / size), n - 1) if n > 1 else 0


@njit(cache=True, inline="always")
def cell_index(xi, yi, zi, lo, size, nc):
    """The cell of the point (xi, yi, zi); coordinates of absent axes are ignored."""
    cx = _axis_cell(xi, lo[0], size, count(nc, 0))
    cy = _axis_cell(yi, lo[1], size, count(nc, 1))
    cz = _axis_cell(zi, lo[2], size, count(nc, 2))
    return (cz * count(nc, 1) + cy) * count(nc, 0) + cx


def build_cells(x, h):
    """Bin particles (finite positions ``x``, smoothing lengths ``h``) into cells of side
    ``h_max`` or more.

    Returns ``(origin, size, nc, start, order, hnear)``: ``nc`` is the tuple of cell
    counts along the ``dim`` axes; particles ``order[start[c]:start[c+1]]`` lie in cell
    ``c``, and ``hnear[c]`` is the largest h in the block of 5 cells a side around c. A
    pair loop must use the ``h`` the cells were built from.
    """
    lo, size, nc, start, order, hnear = _bin(x, h)
    return lo, size, tuple(int(c) for c in nc[: x.shape[1]]), start, order, hnear


@njit(cache=True)
def _bin(x, h):
    """:func:`build_cells` with the cell counts as an array of three."""
    n, dim = x.shape
    lo = np.zeros(AXES)
    hi = np.zeros(AXES)
    for a in range(dim):
        lo[a] = x[0, a]
        hi[a] = x[0, a]
    for i in range(n):
        for a in range(dim):
            if x[i, a] < lo[a]:
                lo[a] = x[i, a]
            if x[i, a] > hi[a]:
                hi[a] = x[i, a]
    size = 0.5 * SUPPORT * h.max()
    maxcells = MAX_CELLS_PER_PARTICLE * n + 16
    while _cell_count(lo, hi, size, dim) > maxcells:
        size *= 2.0
    nc = np.ones(AXES, dtype=np.int64)
    for a in range(dim):
        nc[a] = int((hi[a] - lo[a]) / size) + 1
    ncell = nc[0] * nc[1] * nc[2]
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    hcell = np.zeros(ncell)
    for i in range(n):
        c = cell_index(x[i, 0], x[i, 1] if dim > 1 else 0.0, x[i, 2] if dim > 2 else 0.0,
                       lo, size, (nc[0], nc[1], nc[2]))
        cell[i] = c
        count[c + 1] += 1
        hcell[c] = max(hcell[c], h[i])
    for c in range(ncell):
        count[c + 1] += count[c]
    start = count.copy()
    fill = count[:ncell].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    for a in range(AXES):  # the largest h within two cells, one axis at a time
        hcell = _axis_max(hcell, nc, a)
    return lo, size, nc, start, order, hcell


@njit(cache=True)
def _cell_count(lo, hi, size, dim):
    """Cells of side ``size`` over the box, in floating point: far-flung particles must
    not overflow integers."""
    total = 1.0
    for a in range(dim):
        total *= (hi[a] - lo[a]) / size + 1.0
    return total


@njit(cache=True)
def _axis_max(a, nc, axis):
    """Largest value of ``a`` (per cell) within two cells along ``axis``."""
    stride = 1
    for b in range(axis):
        stride *= nc[b]
    n = nc[axis]
    out = np.empty_like(a)
    for c in range(a.shape[0]):
        k = (c // stride) % n
        m = 0.0
        for d in range(max(k - 2, 0) - k, min(k + 2, n - 1) - k + 1):
            m = max(m, a[c + d * stride])
        out[c] = m
    return out


@njit(cache=True, inline="always")
def chunk(t, nchunks, n):
    """Positions ``[first, end)`` (cell order) of chunk t of a half-pair pass: the
    particles cut into ``nchunks`` runs of consecutive positions, one per thread, each
    visiting only the neighbours after its particles (``forces.py``)."""
    return t * n // nchunks, (t + 1) * n // nchunks


@njit(cache=True, inline="always")
def writers(a, nchunks, n):
    """How many chunks, the first ones, can have written position a's row of a half-pair
    pass: those that begin at or before it."""
    k = 1
    while k < nchunks and chunk(k, nchunks, n)[0] <= a:
        k += 1
    return k


#: Relative slack on search radii, so that round-off in the spans never drops a neighbour.
_SLACK = 1.0 + 1e-12


@njit(cache=True, inline="always")
def search_radius(xi, yi, zi, hi, lo, size, nc, hnear):
    """Radius about particle i (at xi, yi, zi, smoothing length hi) that holds every pair
    support ``(h_i + h_j) SUPPORT / 2`` of its neighbours."""
    return 0.5 * SUPPORT * (hi + hnear[cell_index(xi, yi, zi, lo, size, nc)])


@njit(cache=True, inline="always")
def _span(c, r, lo, size, n):
    """First cell and number of cells along one axis within ``r`` of ``c``."""
    if n == 1:
        return 0, 1
    k0 = max(int((c - r - lo) / size), 0)
    return k0, min(int((c + r - lo) / size), n - 1) - k0 + 1


@njit(cache=True, inline="always")
def rows_around(yi, zi, radius, lo, size, nc):
    """The block of rows (along x) within ``radius`` of the point: ``(ky0, kz0, rows,
    nky)``, rows numbered ``ky - ky0 + nky (kz - kz0)`` from 0 to ``rows - 1``."""
    r = radius * _SLACK
    ky0, nky = _span(yi, r, lo[1], size, count(nc, 1))
    kz0, nkz = _span(zi, r, lo[2], size, count(nc, 2))
    return ky0, kz0, max(nky, 0) * max(nkz, 0), max(nky, 1)


@njit(cache=True, inline="always")
def _gap(c, k, lo, size, n):
    """Distance from coordinate ``c`` to cell slab ``k`` of an axis (0 on absent axes)."""
    if n == 1:
        return 0.0
    below = lo + k * size
    if c < below:
        return below - c
    if c > below + size:
        return c - below - size
    return 0.0


@njit(cache=True, inline="always")
def row_range(row, block, xi, yi, zi, radius, lo, size, nc, start):
    """Positions ``first`` to ``end - 1`` (cell order) of the particles in the cells of
    ``row`` (of ``block``, from ``rows_around``) that the ball of ``radius`` about the
    point reaches: rows away from the centre are trimmed to the ball's chord, so corner
    cells are not visited. ``first == end`` when the ball misses the row."""
    ky0, kz0, _, nky = block
    ky = ky0 + row % nky
    kz = kz0 + row // nky
    r = radius * _SLACK
    dy = _gap(yi, ky, lo[1], size, count(nc, 1))
    dz = _gap(zi, kz, lo[2], size, count(nc, 2))
    chord2 = r * r - dy * dy - dz * dz
    if chord2 <= 0.0:
        return 0, 0
    half = np.sqrt(chord2) * _SLACK
    kx0 = max(int((xi - half - lo[0]) / size), 0)
    kx1 = min(int((xi + half - lo[0]) / size), nc[0] - 1)
    if kx0 > kx1:
        return 0, 0
    cells = (kz * count(nc, 1) + ky) * nc[0]
    return start[cells + kx0], start[cells + kx1 + 1]
