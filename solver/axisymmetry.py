"""Axisymmetric (2D r-z) runs: x >= 0 is the radius r, y the axis (docs/choices.md,
"Axisymmetric runs").

A particle stands for a ring; ``m`` is the ring's mass and ``rho`` the ordinary (3D)
density. The pair sums are the planar ones of ``forces.py`` taken with the area density
``eta = 2 pi r rho`` (mass per unit area of the r-z half plane) in place of rho, and
with ``2 pi r sigma`` in place of sigma (García-Senz, Relaño, Cabezón & Bravo 2009 for
the hydrodynamics; Petschek & Libersky 1993 for the stress). Each pair term is the
plane's, with the areas ``A = m / eta``, weighted by the pair's radius over the ring's
own, ``k_i = c_ij / r_i``: the kinematics of i weigh j by ``A_j k_i``, and the stress
terms of the force and of the energy are their work partners, so that no pair pumps
energy. The pair radius ``c_ij = (s_i + s_j) / 2`` is symmetric, so each pair term is
antisymmetric in i and j as in the plane, and the axial momentum is conserved to
round-off; ``s`` (:func:`pair_radius_table`) is r away from the axis and makes the axial
derivatives exact next to it, where the kernel reaches across. What the plane lacks is
added per particle (:func:`hoop_terms`): the hoop stress's radial force
``-sigma_tt / (rho r)`` and the viscous one, their work, and the hoop strain rate
``v_r / r`` in the continuity equation and in the deviator's trace, each with the pair
sums' own measure of 1/r.
``S_tt = -(S_rr + S_zz)`` follows from the stored 2 x 2 block, as the plane-strain
``S_zz`` does.

Near the axis the kernel reaches past r = 0: every pair loop also sees the particles'
mirror images across the axis (:class:`Mirror`), as Spheral's ``AxisBoundaryRZ`` and
SPHINX's reflected particles do. A mirror image carries the reflected velocity and
stress, so that each pair with a mirror has its partner pair with the other mirror and
momentum and energy stay conserved. A particle that crosses the axis is a ring that
passed through it: it is reflected (:func:`reflect`), which the motion of a ring is.
"""

from functools import lru_cache

import numpy as np
from numba import njit, prange

from .kernels import SUPPORT, kernel_wq

#: The radius of 1/r is held at this fraction of h or more: a ring cannot sit on the
#: axis. The lattice starts at r = spacing/2 = h/3, so a run meets the floor only when a
#: particle is driven onto the axis.
AXIS_FLOOR = 0.1
#: Mirror images are made of the particles within this many supports of the axis: those
#: within one support reach a real particle, and within two their own neighbourhoods are
#: complete, so that an image's correction matrix and density are those of its source.
MIRROR_SUPPORTS = 2.0

#: How a per-particle array changes under the reflection r -> -r.
SCALAR, VECTOR, TENSOR = 0, 1, 2


#: Step (in r / h) of the pair radius's table, and the radius (in h) beyond which the
#: pair radius is the ring's own.
PAIR_RADIUS_STEP = 0.01
PAIR_RADIUS_REACH = 4.0


@njit(cache=True, parallel=True)
def ring_factor(x, h, table, out, radii):
    """``out = 2 pi max(r, AXIS_FLOOR h)``: the planar sums' factor of rho and sigma;
    ``radii`` receives each ring's pair radius ``s`` (``pair_radius_table``) and ``1 / r``
    (the r of ``out``)."""
    for i in prange(x.shape[0]):
        r = max(x[i, 0], AXIS_FLOOR * h[i])
        out[i] = 2.0 * np.pi * r
        zeta = x[i, 0] / h[i] / PAIR_RADIUS_STEP
        k = int(zeta)
        phi = 0.0
        if k < table.shape[0] - 1:
            f = zeta - k
            phi = (1.0 - f) * table[k] + f * table[k + 1]
        radii[i, 0] = max(r + h[i] * phi, AXIS_FLOOR * h[i])
        radii[i, 1] = 1.0 / r


@lru_cache(maxsize=None)
def pair_radius_table(kernel):
    """``phi(zeta)`` at ``zeta = k PAIR_RADIUS_STEP``: a ring at r has the pair radius
    ``s = r + h phi(r / h)``, and a pair's radius is ``(s_i + s_j) / 2``.

    The pair sums weigh each neighbour by the pair's radius over the ring's own. Far from
    the axis ``(r_i + r_j) / 2`` makes the sums the plane's to second order; next to it
    the kernel reaches the mirror images, and the mean of ``|r|`` over the kernel exceeds
    r. ``s`` is the solution of ``s(r) + integral s(|r'|) M(r - r') dr' = 2 r`` (M the
    kernel's marginal along r), which makes the axial derivative of a field exact at
    every r in the continuum limit: the axial force and strain rate next to the axis."""
    du = PAIR_RADIUS_STEP
    t = np.arange(0.0, SUPPORT, du / 4) + du / 8  # the marginal by the midpoint rule
    u = np.arange(0.0, SUPPORT + 2 * du, du)
    grid = np.linspace(0.0, SUPPORT, 4001)  # W(q) of unit h, interpolated
    w = np.interp(np.hypot(u[:, None], t[None, :]), grid,
                  [kernel_wq(kernel, q, 1.0, 2) for q in grid], right=0.0)
    marginal = 2.0 * w.sum(axis=1) * (du / 4)
    n = int(PAIR_RADIUS_REACH / du)
    r = (np.arange(n + int(SUPPORT / du) + 2) + 0.5) * du
    k = np.arange(len(r))

    def m(d):
        return np.where(d < len(marginal), marginal[np.minimum(d, len(marginal) - 1)], 0.0)

    op = (m(np.abs(k[:, None] - k[None, :])) + m(k[:, None] + k[None, :] + 1)) * du
    op[np.diag_indices(len(r))] += 1.0
    s = np.linalg.solve(op[:n, :n], 2.0 * r[:n] - op[:n, n:] @ r[n:])
    phi = np.interp(np.arange(n) * du, r[:n], s - r[:n])
    phi[-1] = 0.0
    return phi


class Mirror:
    """The mirror images across the axis of the particles near it, at one instant."""

    def __init__(self, x, h):
        reach = MIRROR_SUPPORTS * SUPPORT * (h.max() if len(h) else 0.0)
        self.n = len(h)
        self.source = np.nonzero(x[:, 0] < reach)[0]

    def extend(self, a, kind):
        """``a`` followed by its rows for the images (None and zero-row arrays as they are)."""
        if a is None or a.shape[0] != self.n:
            return a
        image = a[self.source]
        if kind == VECTOR:
            image[:, 0] = -image[:, 0]
        elif kind == TENSOR:
            image[:, 0, 1] = -image[:, 0, 1]
            image[:, 1, 0] = -image[:, 1, 0]
        return np.concatenate((a, image))


@njit(cache=True, parallel=True)
def hoop_terms(ring, nn, hoop_sums, v, rho, p, S, damage, continuity, drho_planar, dv, de,
               drho, hoop):
    """Add the hoop terms to the planar rates of each particle (in place).

    ``ring`` is :func:`ring_factor`'s ``2 pi r``; ``hoop_sums`` the pair loop's
    ``g = sum_j A_j 2 (k_i - 1) dW_ij/dr_i`` (its measure of 1/r) and the radial force of
    i's share of the viscosity (``forces.py``). The hoop force ``-sigma_tt / rho * g``
    takes g for 1/r: it is what the pair sums' radial force on a uniform stress holds
    beyond the plane's, so that a uniform stress is in equilibrium next to the axis too
    (the kernel reaches across the axis; with the exact 1/r the first column is pushed
    outward at about P / (rho r)). The hoop strain rate is ``v_r g`` with the same g, so
    that the hoop force is the one the hoop strain's work implies. The viscous
    pressure's hoop force cancels the radial force of i's share of it (without it, a
    shock along the axis drives the particles toward the axis). Each hoop force does
    work ``-a_r v_r``, which keeps the total energy conserved. ``drho = rho/eta d eta/dt
    - rho v_r g`` (with ``continuity``; ``drho_planar`` is the pair loop's ``d eta/dt``);
    ``hoop`` (a row per particle with strength) receives ``v_r g``. ``S`` (zero rows for a
    fluid) gives ``S_tt``; a failed particle (``damage`` >= 1) counts with S = 0, as in
    the pair sums.
    """
    n = ring.shape[0]
    strength = S.shape[0] == n
    failure = damage.shape[0] == n
    for i in prange(n):
        g = hoop_sums[i, 0]  # the pair sums' 1/r
        if nn[i] == 0:  # a ring alone: no pair sum to balance, and its own 1/r
            g = 2.0 * np.pi / ring[i]
        rate = v[i, 0] * g
        s_tt = 0.0
        if strength and not (failure and damage[i] >= 1.0):
            s_tt = -(S[i, 0, 0] + S[i, 1, 1])
        a_r = hoop_sums[i, 1] - (s_tt - p[i]) / rho[i] * g
        dv[i, 0] += a_r
        de[i] -= a_r * v[i, 0]
        if continuity:
            drho[i] = drho_planar[i] / ring[i] - rho[i] * rate
        if strength:
            hoop[i] = rate


@njit(cache=True)
def reflect(x, vectors, tensors):
    """Reflect the particles that crossed the axis (x < 0) back to r = -x, turning the
    radial component of each of ``vectors`` and the rz component of each of ``tensors``
    (tuples of (N, ...) arrays; a zero-row array is skipped). Returns how many."""
    count = 0
    for i in range(x.shape[0]):
        if x[i, 0] >= 0.0:
            continue
        count += 1
        x[i, 0] = -x[i, 0]
        for a in vectors:
            a[i, 0] = -a[i, 0]
        for t in tensors:
            if t.shape[0] == x.shape[0]:
                t[i, 0, 1] = -t[i, 0, 1]
                t[i, 1, 0] = -t[i, 1, 0]
    return count
