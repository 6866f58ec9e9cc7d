"""Cell-list neighbour search, linear in the number of particles.

Particles are binned into square cells by a counting sort (O(N + cells)). A pair loop
visits, for particle i, the cells that a disc of radius ``R_i = h_i + h_max`` about it
reaches (every pair support ``h_i + h_j`` fits in it), row by row along the disc's chord
(``row_span``, ``col_span``): any cell size is correct, and cells of side ``h_max``
(half the largest support) visit about half the candidates of a 3 x 3 block of
support-sized cells. 1D uses a single row of cells. The grid is capped at a few cells
per particle so that a particle flung far away cannot blow up memory; cells then grow
instead.
"""

import numpy as np
from numba import njit

MAX_CELLS_PER_PARTICLE = 4


@njit(cache=True)
def build_cells(x, support):
    """Bin particles into cells of side >= ``support`` (any positive length). Positions
    must be finite.

    Returns ``(origin, size, ncx, ncy, start, order)``: particle ``order[start[c]:start[c+1]]``
    lie in cell ``c = cy * ncx + cx``.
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
    size = support
    maxcells = MAX_CELLS_PER_PARTICLE * n + 16
    # the cap is tested in floating point: far-flung particles must not overflow integers
    while ((hi[0] - lo[0]) / size + 1.0) * ((hi[1] - lo[1]) / size + 1.0) > maxcells:
        size *= 2.0
    ncx = int((hi[0] - lo[0]) / size) + 1
    ncy = int((hi[1] - lo[1]) / size) + 1 if dim > 1 else 1
    ncell = ncx * ncy
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        cx = min(int((x[i, 0] - lo[0]) / size), ncx - 1)
        cy = min(int((x[i, 1] - lo[1]) / size), ncy - 1) if dim > 1 else 0
        c = cy * ncx + cx
        cell[i] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    start = count.copy()
    fill = count[:ncell].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return lo, size, ncx, ncy, start, order


#: Relative slack on search radii, so that round-off in the spans never drops a neighbour.
_SLACK = 1.0 + 1e-12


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
