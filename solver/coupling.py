"""Groups and disconnects (docs/model.md section 5): the pair weight ``w_ij``.

A pair in tension whose particles are in two different groups a and b gets
``w = weights[a, b]`` (``1 - f`` of their disconnect factor); a pair in tension with
either particle failed gets ``w = 0``. Everything else has ``w = 1``. The tension test
and the weight are symmetric in i and j, so every pair sum that ``w`` multiplies keeps
its conservation.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

NORMAL_STRESS, PRESSURE, SEPARATION = 0, 1, 2
TENSION_CODES = {"normal_stress": NORMAL_STRESS, "pressure": PRESSURE, "separation": SEPARATION}

#: Columns of the per-particle, per-other-group pair counts, and their labels.
CROSS, TENSION, CUT, PARTIAL = range(4)
NSTATS = 4
PAIR_COUNTS = ("neighbours", "in_tension", "cut", "partial")


class PairCoupling(NamedTuple):
    """The coupling as the pair loops read it (``sphstudy.spec.CouplingTable`` turned
    into arrays by the scene).

    ``weights[a, b]`` is the tension weight of groups a and b (1 on the diagonal);
    ``objects`` is whether any weight differs from 1; ``criterion`` the tension test
    (``TENSION_CODES``); ``cut_damaged`` whether pairs in tension with a failed particle
    are cut; ``stress_only`` whether a weight outside [0, 1] reaches only the stress
    force and its work, every other pair term taking it held in [0, 1] (``clipped``).
    """

    weights: np.ndarray
    objects: bool
    criterion: int
    cut_damaged: bool
    stress_only: bool


#: A scene without groups: every pair has w = 1.
NO_COUPLING = PairCoupling(np.ones((1, 1)), False, NORMAL_STRESS, False, True)


@njit(cache=True)  # not inlined in numba's IR: its ``sig is None`` branch is pruned by type
def in_tension(criterion, i, j, nx, ny, nz, vdotx, sig, rho, p, dim):
    """Is pair (i, j) in tension? ``n = (nx, ny, nz)`` is the unit vector from j to i
    (components beyond ``dim`` are 0).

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
    if dim > 1:
        si += 2.0 * nx * ny * sig[i, 0, 1] + ny * ny * sig[i, 1, 1]
        sj += 2.0 * nx * ny * sig[j, 0, 1] + ny * ny * sig[j, 1, 1]
    if dim > 2:
        si += 2.0 * (nx * sig[i, 0, 2] + ny * sig[i, 1, 2]) * nz + nz * nz * sig[i, 2, 2]
        sj += 2.0 * (nx * sig[j, 0, 2] + ny * sig[j, 1, 2]) * nz + nz * nz * sig[j, 2, 2]
    return rho[i] * rho[i] * si + rho[j] * rho[j] * sj > 0.0


@njit(cache=True)  # not inlined in numba's IR, as in_tension: ``group``, ``damage`` may be None
def pair_kind(group, damage, i, j, gi):
    """``(gj, cross, failed)`` of pair (i, j), i in group ``gi``: j's group (-1 without
    groups), whether the two lie in different groups, whether either has failed. Only
    such pairs can have a weight other than 1."""
    gj = group[j] if group is not None else -1
    cross = gi >= 0 and gj >= 0 and gi != gj
    failed = False
    if damage is not None:
        failed = damage[i] >= 1.0 or damage[j] >= 1.0
    return gj, cross, failed


@njit(cache=True, inline="always")
def pair_weight(tension, gi, gj, weights, objects, damaged):
    """``w_ij`` of a pair: ``weights[gi, gj]`` across groups in tension, 0 if failed and
    in tension."""
    if not tension:
        return 1.0
    w = 1.0
    if objects and gi >= 0 and gj >= 0 and gi != gj:
        w = weights[gi, gj]
    if damaged:
        w = 0.0
    return w


@njit(cache=True, inline="always")
def clipped(w):
    """``w`` held in [0, 1]: the weight of the kinematic, viscous and artificial-stress
    terms when ``stress_only`` (docs/model.md section 5). A negative weight there turns
    the continuity sum and the strain rate against the motion and the viscosity into
    anti-damping, which runs away (docs/choices.md, "Weights outside [0, 1]")."""
    return min(max(w, 0.0), 1.0)
