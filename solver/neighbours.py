"""Cell-list neighbour search, linear in the number of particles.

Particles are binned into square cells no smaller than the largest kernel support, by a
counting sort (O(N + cells)). Pair loops then visit the 3^d cells around a particle's
own cell. 1D uses a single row of cells. The grid is capped at a few cells per particle
so that a particle flung far away cannot blow up memory; cells then grow instead.
"""

import numpy as np
from numba import njit

MAX_CELLS_PER_PARTICLE = 4


@njit(cache=True)
def build_cells(x, support):
    """Bin particles into cells of side >= ``support``. Positions must be finite.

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


@njit(cache=True, inline="always")
def cell_of(xi, yi, lo, size, ncx, ncy):
    """Cell coordinates of a point (clamped to the grid)."""
    cx = min(max(int((xi - lo[0]) / size), 0), ncx - 1)
    cy = min(max(int((yi - lo[1]) / size), 0), ncy - 1)
    return cx, cy
