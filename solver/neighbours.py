"""Cell-list neighbour search, linear in the number of particles.

Particles are binned into square cells of side ``h_max`` by a counting sort; particle i
visits the cells that the disc of radius ``h_i + hnear_c`` reaches, row by row
(``row_span``, ``col_span``), ``hnear_c`` being the largest h within two cells
(docs/choices.md, "Neighbour search and memory locality"). The grid is capped at a few
cells per particle so that a particle flung far away cannot blow up memory.
"""

import numpy as np
from numba import njit

from .kernels import SUPPORT

MAX_CELLS_PER_PARTICLE = 4


@njit(cache=True, inline="always")
def cell_index(xi, yi, lo, size, ncx, ncy):
    """The cell of the point (xi, yi) (yi is ignored in 1D, where ``ncy`` is 1)."""
    cx = min(int((xi - lo[0]) / size), ncx - 1)
    cy = min(int((yi - lo[1]) / size), ncy - 1) if ncy > 1 else 0
    return cy * ncx + cx


@njit(cache=True)
def build_cells(x, h):
    """Bin particles (finite positions ``x``, smoothing lengths ``h``) into cells of side
    ``h_max`` or more.

    Returns ``(origin, size, ncx, ncy, start, order, hnear)``: particles
    ``order[start[c]:start[c+1]]`` lie in cell ``c = cy * ncx + cx``, and ``hnear[c]`` is
    the largest h in the 5 x 5 block of cells around c. A pair loop must use the ``h``
    the cells were built from.
    """
    n, dim = x.shape
    lo = np.empty(2)
    hi = np.empty(2)
    lo[:] = 0.0
    hi[:] = 0.0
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
    # the cap is tested in floating point: far-flung particles must not overflow integers
    while ((hi[0] - lo[0]) / size + 1.0) * ((hi[1] - lo[1]) / size + 1.0) > maxcells:
        size *= 2.0
    ncx = int((hi[0] - lo[0]) / size) + 1
    ncy = int((hi[1] - lo[1]) / size) + 1 if dim > 1 else 1
    ncell = ncx * ncy
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    hcell = np.zeros(ncell)
    for i in range(n):
        c = cell_index(x[i, 0], x[i, 1] if dim > 1 else 0.0, lo, size, ncx, ncy)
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
    return lo, size, ncx, ncy, start, order, _block_max(hcell, ncx, ncy)


@njit(cache=True)
def _block_max(a, ncx, ncy):
    """Largest value of ``a`` (per cell) in the 5 x 5 block around each cell (5 in 1D):
    two passes, along rows then along columns."""
    rows = np.empty_like(a)
    for cy in range(ncy):
        for cx in range(ncx):
            m = 0.0
            for bx in range(max(cx - 2, 0), min(cx + 2, ncx - 1) + 1):
                m = max(m, a[cy * ncx + bx])
            rows[cy * ncx + cx] = m
    out = np.empty_like(a)
    for cy in range(ncy):
        for cx in range(ncx):
            m = 0.0
            for by in range(max(cy - 2, 0), min(cy + 2, ncy - 1) + 1):
                m = max(m, rows[by * ncx + cx])
            out[cy * ncx + cx] = m
    return out


#: Relative slack on search radii, so that round-off in the spans never drops a neighbour.
_SLACK = 1.0 + 1e-12


@njit(cache=True, inline="always")
def search_radius(xi, yi, hi, lo, size, ncx, ncy, hnear):
    """Radius about particle i (at xi, yi, smoothing length hi) that holds every pair
    support ``(h_i + h_j) SUPPORT / 2`` of its neighbours."""
    return 0.5 * SUPPORT * (hi + hnear[cell_index(xi, yi, lo, size, ncx, ncy)])


@njit(cache=True, inline="always")
def row_span(yi, radius, lo, size, ncy):
    """First and last cell row within ``radius`` of ``yi`` (row 0 only in 1D)."""
    if ncy == 1:
        return 0, 0
    r = radius * _SLACK
    return max(int((yi - r - lo[1]) / size), 0), min(int((yi + r - lo[1]) / size), ncy - 1)


@njit(cache=True, inline="always")
def col_span(ky, xi, yi, radius, lo, size, ncx, ncy):
    """First and last cell column of row ``ky`` that the disc of ``radius`` about
    ``(xi, yi)`` reaches (first > last when it misses the row): rows far from the centre
    are trimmed to the disc's chord, so corner cells are not visited."""
    r = radius * _SLACK
    half = r
    if ncy > 1:
        ylo = lo[1] + ky * size
        d = 0.0
        if yi < ylo:
            d = ylo - yi
        elif yi > ylo + size:
            d = yi - ylo - size
        if d >= r:
            return 1, 0
        half = np.sqrt(r * r - d * d) * _SLACK
    return max(int((xi - half - lo[0]) / size), 0), min(int((xi + half - lo[0]) / size), ncx - 1)
