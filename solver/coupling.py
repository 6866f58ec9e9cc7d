"""Groups and disconnects (MODEL.md section 5): the pair weight ``w_ij``.

A pair in tension whose particles are in two different groups gets ``w = 1 - f_AB``
(``F[a, b]`` of the factor table); a pair in tension with either particle failed gets
``w = 0``. Everything else has ``w = 1``. The tension test and the weight are symmetric
in i and j, so every pair sum that ``w`` multiplies keeps its conservation.
"""

from numba import njit

NORMAL_STRESS, PRESSURE, SEPARATION = 0, 1, 2
TENSION_CODES = {"normal_stress": NORMAL_STRESS, "pressure": PRESSURE, "separation": SEPARATION}

#: Columns of the per-particle, per-other-group pair counts.
CROSS, TENSION, CUT, PARTIAL = range(4)
NSTATS = 4


@njit(cache=True)  # not inlined in numba's IR: its ``sig is None`` branch is pruned by type
def in_tension(criterion, i, j, nx, ny, vdotx, sig, rho, p, two_d):
    """Is pair (i, j) in tension? ``n = (nx, ny)`` is the unit vector from j to i.

    ``normal_stress``: ``(n.sigma_i.n + n.sigma_j.n) / 2 > 0``, with ``sig = sigma/rho^2``
    (``None`` for a fluid, whose normal stress is ``-P``: then as ``pressure``);
    ``pressure``: ``P_i + P_j < 0``; ``separation``: ``v_ij.x_ij > 0``.
    """
    if criterion == SEPARATION:
        return vdotx > 0.0
    if criterion == PRESSURE or sig is None:
        return p[i] + p[j] < 0.0
    si = nx * nx * sig[i, 0, 0]
    sj = nx * nx * sig[j, 0, 0]
    if two_d:
        si += 2.0 * nx * ny * sig[i, 0, 1] + ny * ny * sig[i, 1, 1]
        sj += 2.0 * nx * ny * sig[j, 0, 1] + ny * ny * sig[j, 1, 1]
    return rho[i] * rho[i] * si + rho[j] * rho[j] * sj > 0.0


@njit(cache=True, inline="always")
def pair_weight(tension, gi, gj, factors, objects, damaged):
    """``w_ij`` of a pair: ``1 - f`` across groups in tension, 0 if failed and in tension."""
    if not tension:
        return 1.0
    w = 1.0
    if objects and gi >= 0 and gj >= 0 and gi != gj:
        w = 1.0 - factors[gi, gj]
    if damaged:
        w = 0.0
    return w
