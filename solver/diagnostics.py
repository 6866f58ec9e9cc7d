"""Integral quantities for the history (docs/model.md section 9), probe sampling and the
particle-order measures of the stability checks."""

import numpy as np
from numba import njit, prange

from .kernels import SUPPORT, kernel_w
from .components import difference, dot, vector
from .neighbours import chunk, row_range, rows_around, search_radius, writers


@njit(cache=True)
def region_sums(m, x, v, e, region, nregion):
    """Per region: mass, mass-weighted position, momentum, kinetic and internal energy."""
    n, dim = x.shape
    mass = np.zeros(nregion)
    mx = np.zeros((nregion, dim))
    mom = np.zeros((nregion, dim))
    ke = np.zeros(nregion)
    ie = np.zeros(nregion)
    for i in range(n):
        r = region[i]
        mi = m[i]
        mass[r] += mi
        v2 = 0.0
        for d in range(dim):
            mx[r, d] += mi * x[i, d]
            mom[r, d] += mi * v[i, d]
            v2 += v[i, d] * v[i, d]
        ke[r] += 0.5 * mi * v2
        ie[r] += mi * e[i]
    return mass, mx, mom, ke, ie


def history_row(state, nregion, axisymmetric=False):
    """One history record: totals and per-region values, as a dict of arrays. In an
    axisymmetric run the radial components of momenta and centres of mass are 0 (those
    of the bodies of revolution the rings make up)."""
    mass, mx, mom, ke, ie = region_sums(state.m, state.x, state.v, state.e, state.mat, nregion)
    if axisymmetric:
        mx[:, 0] = mom[:, 0] = 0.0
    return {
        "time": state.t,
        "dt": state.dt,
        "step": state.step,
        "total_mass": mass.sum(),
        "total_momentum": mom.sum(axis=0),
        "kinetic_energy": ke.sum(),
        "internal_energy": ie.sum(),
        "total_energy": ke.sum() + ie.sum(),
        "region_mass": mass,
        "region_center_of_mass": mx / mass[:, None],
        "region_momentum": mom,
        "region_kinetic_energy": ke,
    }


def nearest_particle(x, point):
    """Index of the particle nearest ``point`` (the particle a Lagrangian probe follows)."""
    return int(np.argmin(np.sum((x - np.asarray(point)[None, : x.shape[1]]) ** 2, axis=1)))


@njit(cache=True)
def interpolate(x, m, rho, h, values, point, kernel):
    """SPH estimate ``sum_j (m_j / rho_j) A_j W(|p - x_j|, h_j)`` at a fixed point, and the
    number of particles whose support reaches it.

    ``values`` is (N, k); returns k numbers, NaN where no particle reaches the point (a
    sum over nobody is no estimate, not zero).
    """
    n, dim = x.shape
    out = np.zeros(values.shape[1])
    count = 0
    for j in range(n):
        r2 = 0.0
        for d in range(dim):
            dd = point[d] - x[j, d]
            r2 += dd * dd
        if r2 < (SUPPORT * h[j]) ** 2:
            count += 1
            w = m[j] / rho[j] * kernel_w(kernel, np.sqrt(r2), h[j], dim)
            for k in range(values.shape[1]):
                out[k] += w * values[j, k]
    if count == 0:
        out[:] = np.nan
    return out, count


@njit(cache=True)
def mean_nearest_distance(x, a, b):
    """Mean over particles ``a`` of the distance to their nearest particle in ``b``."""
    dim = x.shape[1]
    total = 0.0
    for i in a:
        best = np.inf
        for j in b:
            r2 = 0.0
            for d in range(dim):
                dd = x[i, d] - x[j, d]
                r2 += dd * dd
            if r2 < best:
                best = r2
        total += np.sqrt(best)
    return total / max(len(a), 1)


@njit(cache=True)
def group_pair_counts(stats, members, b):
    """Neighbour pairs between the particles ``members`` (of one group) and group b: all,
    in tension, cut, partially coupled (int64, as numpy sums int32). A loop: the history
    takes them every step, and a fancy-indexed copy of the members' rows cost 20 times
    more."""
    out = np.zeros(stats.shape[2], dtype=np.int64)
    for i in members:
        for k in range(stats.shape[2]):
            out[k] += stats[i, b, k]
    return out


@njit(cache=True, parallel=True)
def closest_pair_fraction(x, m, rho, h, lo, size, nc, start, order, hnear, acc, out):
    """``out_i = min_j r_ij / d_ij`` over neighbours within the support, with
    ``d_ij = (d_i + d_j) / 2`` and ``d_i = (m_i / rho_i)^(1/dim)`` the local particle
    spacing: 1 on an undisturbed lattice, near 0 where particles clump in pairs; inf for
    a particle without neighbours. The spacing comes from the density, not from h, so the
    measure does not depend on how h is chosen.

    Each pair is computed once, as in ``forces.pair_rates``: ``acc`` (chunks, N, at least
    1) takes each chunk's smallest ``(r_ij / d_ij)^2`` per position in cell order. A
    minimum does not depend on the order it is taken in, so the measure is the same for
    every number of chunks."""
    n = x.shape[0]
    dim = len(nc)
    nchunks = acc.shape[0]
    spacing = np.empty(n)
    for i in prange(n):
        spacing[i] = (m[i] / rho[i]) ** (1.0 / dim)
    for t in prange(nchunks):  # t as int64: a prange index is unsigned in the loop
        _closest_chunk(np.int64(t), x, h, spacing, lo, size, nc, start, order, hnear, acc)
    for a in prange(n):
        best = np.inf  # of (r_ij / d_ij)^2: one square root per particle, not per pair
        for t in range(writers(np.int64(a), nchunks, n)):
            best = min(best, acc[t, a, 0])
        out[order[a]] = np.sqrt(best)


@njit(cache=True)
def _closest_chunk(t, x, h, spacing, lo, size, nc, start, order, hnear, acc):
    """Chunk t of ``closest_pair_fraction``, into ``acc[t]``: a function of its own, so
    that the parallel loop stays small (numba's parfor passes take compile time by the
    size of the loop's body)."""
    n = x.shape[0]
    dim = len(nc)
    begin, end_a = chunk(t, acc.shape[0], n)
    buf = acc[t]
    for a in range(begin, n):  # rows before ``begin`` this chunk never writes
        buf[a, 0] = np.inf
    for a in range(begin, end_a):
        i = np.uint64(order[a])  # unsigned: no wraparound on the loads (pair_rates)
        di = spacing[i]
        hi = h[i]
        xi, yi, zi = vector(x, i, dim)
        best = buf[a, 0]  # what earlier particles of the chunk found
        reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
        block = rows_around(yi, zi, reach, lo, size, nc)
        for row in range(block[2]):
            first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
            for k in range(max(first, a + 1), end):
                j = np.uint64(order[k])
                dx, dy, dz = difference(xi, yi, zi, x, j, dim)
                r2 = dot(dx, dy, dz, dx, dy, dz, dim)
                rs = SUPPORT * 0.5 * (hi + h[j])
                if r2 < rs * rs:
                    dij = 0.5 * (di + spacing[j])
                    f = r2 / (dij * dij)
                    best = min(best, f)
                    buf[k, 0] = min(buf[k, 0], f)
        buf[a, 0] = best
