"""Cell-ordered copies of per-particle arrays, for memory locality in the pair loop.

The pair loop reads every neighbour's position, velocity, density, stress, ... In the
particles' own order, neighbours are scattered through memory once a body deforms; in
the cell list's order, the particles of a cell, and of its neighbouring cells along a
row, are adjacent. ``gather`` copies the inputs into cell order (O(N)); the pair loop
runs on the copies and writes each particle's rates to its row in the particles' own
order. Each particle sees its neighbours in the cell list's sequence either way.
"""

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def gather(src, order, dst):
    """``dst[a] = src[order[a]]`` for (N, k) arrays."""
    for a in prange(order.shape[0]):
        i = np.uint64(order[a])  # unsigned: numba drops the negative-index wraparound
        for k in range(src.shape[1]):
            dst[a, k] = src[i, k]


def rows(a, n):
    """``a`` as an (N, k) view when it has a row per particle, else None."""
    return a.reshape(n, -1) if a.shape[0] == n and a.size else None
