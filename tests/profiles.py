"""Measurements on particle profiles: wave fronts, plateaus, yield onset.

Profiles are values along x (1D, or the particles near a line in 2D), sorted by x.
These are what the verification compares with the exact answers of ``exact``.
"""

import numpy as np


def profile(x, values, select=None):
    """Sort ``values`` by ``x`` over the particles in ``select`` (a mask; all if None)."""
    if select is not None:
        x, values = x[select], values[select]
    order = np.argsort(x)
    return x[order], values[order]


def leading_front(x, values, level):
    """Position where a right-running front last falls through ``level``, interpolated.

    ``x`` sorted; the front is the right-most crossing from above ``level`` to below.
    """
    above = np.nonzero(values > level)[0]
    if len(above) == 0 or above[-1] + 1 >= len(x):
        raise ValueError(f"no front crossing level {level:g}")
    i = above[-1]
    return x[i] + (x[i + 1] - x[i]) * (values[i] - level) / (values[i] - values[i + 1])


def plateau(x, values, lo, hi):
    """Median of ``values`` strictly between ``lo`` and ``hi`` (robust to a few outliers)."""
    inside = (x > lo) & (x < hi)
    if not inside.any():
        raise ValueError(f"no particle between {lo:g} and {hi:g}")
    return float(np.median(values[inside]))


def front_speed(times, positions):
    """Least-squares speed of a front from its positions at several times."""
    return float(np.polyfit(np.asarray(times), np.asarray(positions), 1)[0])


def yield_onset_stress(x, stress, seq, yield_stress):
    """Longitudinal stress where a right-running elastic ramp first reaches yield.

    Scanning from the front backward, the last particles with ``seq < Y`` are elastic;
    ``stress`` is extrapolated linearly in ``seq`` from the two nearest of them to
    ``seq = Y``. In uniaxial strain this is the Hugoniot elastic limit, independent of
    how much the ramp is smeared.
    """
    plastic = np.nonzero(seq >= yield_stress * (1.0 - 1e-9))[0]
    if len(plastic) == 0:
        raise ValueError("no particle at yield")
    i = plastic[-1]
    a, b = i + 1, i + 2
    if b >= len(x):
        raise ValueError("yield reached at the end of the profile")
    slope = (stress[b] - stress[a]) / (seq[b] - seq[a])
    return float(stress[a] + slope * (yield_stress - seq[a]))
