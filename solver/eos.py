"""Mie-Grueneisen equation of state on a linear Us-Up Hugoniot (docs/model.md section 3).

Material parameters live in one row of a table (see ``materials.py``) so that a
particle's material is an integer index and one compiled loop serves all materials.
"""

from numba import njit, prange

from .materials import C0, GAMMA0, GAMMA1, PMIN, RHO0, S

#: Compression is limited to ``s * eta <= ETA_LIMIT`` (below the Hugoniot singularity at 1).
ETA_LIMIT = 0.99
#: Sound speed floor, as a fraction of the material's c0.
CSQ_FLOOR = 1.0e-6


@njit(cache=True)
def linear_us_up(rho, e, row):
    """Return (P, c^2, limited) for one particle.

    ``P = P_H + rho0 Gamma(eta) (e - e_H)`` with ``P_H = rho0 c0^2 eta / (1 - s eta)^2`` in
    compression and ``rho0 c0^2 eta`` in expansion, clipped below at ``pmin``.
    ``c^2 = dP/drho|_e + (P / rho^2) dP/de|_rho`` is taken from the unclipped pressure
    and floored at ``CSQ_FLOOR c0^2``. ``limited`` is True when eta was held below the
    singularity ``s eta = 1``.
    """
    rho0 = row[RHO0]
    c0 = row[C0]
    s = row[S]
    k = rho0 * c0 * c0
    eta = 1.0 - rho0 / rho
    limited = False
    if s > 0.0 and s * eta > ETA_LIMIT:
        eta = ETA_LIMIT / s
        limited = True
    if eta > 0.0:
        d = 1.0 - s * eta
        ph = k * eta / (d * d)
        dph = k * (1.0 + s * eta) / (d * d * d)
        eh = ph * eta / (2.0 * rho0)
        deh = (dph * eta + ph) / (2.0 * rho0)
    else:
        ph = k * eta
        dph = k
        eh = 0.0
        deh = 0.0
    # the usual Mie-Grueneisen form: dP/de|_rho = rho0 Gamma(eta), which is constant when
    # gamma1 = 0 (docs/model.md section 3)
    dp_de = rho0 * (row[GAMMA0] + row[GAMMA1] * eta)
    p = ph + dp_de * (e - eh)
    dp_deta = dph - dp_de * deh + rho0 * row[GAMMA1] * (e - eh)
    csq = dp_deta * rho0 / (rho * rho) + p * dp_de / (rho * rho)
    floor = CSQ_FLOOR * c0 * c0
    if not csq > floor:  # also catches NaN so that the health check sees P, not c
        csq = floor
    if p < row[PMIN]:
        p = row[PMIN]
    return p, csq, limited


@njit(cache=True, parallel=True)
def evaluate_eos(rho, e, mat, table, p, csq, damage):
    """Fill ``p`` and ``csq`` for all particles; return how many were limited.

    With the ``pmin`` failure model ``damage`` has a row per particle (else none): a
    particle whose pressure reaches a negative ``pmin`` is failed (damage 1) from then on,
    and a failed particle carries no tension (``P >= 0``). A material with ``pmin = 0``
    carries no tension anyway and never fails by this model.
    """
    n = rho.shape[0]
    failure = damage.shape[0] == n
    nlim = 0
    for i in prange(n):
        pi, ci, lim = linear_us_up(rho[i], e[i], table[mat[i]])
        if failure:
            pmin = table[mat[i], PMIN]
            if damage[i] < 1.0 and pmin < 0.0 and pi <= pmin:
                damage[i] = 1.0
            if damage[i] >= 1.0 and pi < 0.0:
                pi = 0.0
        p[i] = pi
        csq[i] = ci
        if lim:
            nlim += 1
    return nlim
