"""Exact references the verification compares against (docs/model.md section 10).

Planar impact of two linear Us-Up Hugoniots (the impedance match), the elastic
precursor of an elastic-perfectly-plastic solid in uniaxial strain, and the full wave
structure of a planar impact of any two materials, with or without strength, from the
exact jump conditions (each side: elastic precursor and plastic shock, one elastic shock
below yield, or one overdriven shock), with the exact profiles these give at any time.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from solver import ETA_LIMIT, linear_us_up
from solver.materials import RHO0, S, SHEAR, YIELD


@dataclass(frozen=True)
class Hugoniot:
    """A linear Us-Up Hugoniot ``Us = c0 + s up`` at initial density ``rho0``."""

    rho0: float
    c0: float
    s: float

    def pressure(self, up):
        return self.rho0 * (self.c0 + self.s * up) * up

    def shock_speed(self, up):
        return self.c0 + self.s * up


@dataclass(frozen=True)
class ImpactState:
    """The shocked state of a planar impact: interface velocity, pressure, shock speeds."""

    u: float
    pressure: float
    shock_speed_flyer: float  # relative to the unshocked flyer
    shock_speed_target: float  # in the lab frame (target at rest)


def impedance_match(flyer: Hugoniot, target: Hugoniot, velocity: float) -> ImpactState:
    """Solve ``rhoA (c0A + sA (V - u)) (V - u) = rhoB (c0B + sB u) u`` for u in (0, V).

    Expanded, it is ``a u^2 - b u + c = 0`` with ``a = rhoA sA - rhoB sB``,
    ``b = 2 rhoA sA V + rhoA c0A + rhoB c0B``, ``c = rhoA sA V^2 + rhoA c0A V``; the root
    in (0, V) is taken in the form that stays accurate as ``a -> 0``.
    """
    ra, rb = flyer.rho0, target.rho0
    a = ra * flyer.s - rb * target.s
    b = 2.0 * ra * flyer.s * velocity + ra * flyer.c0 + rb * target.c0
    c = ra * flyer.s * velocity**2 + ra * flyer.c0 * velocity
    u = 2.0 * c / (b + np.sqrt(b * b - 4.0 * a * c))
    return ImpactState(u=u, pressure=target.pressure(u),
                       shock_speed_flyer=flyer.shock_speed(velocity - u),
                       shock_speed_target=target.shock_speed(u))


def longitudinal_speed(rho0, c0, shear_modulus):
    """Elastic precursor speed ``c_L = sqrt((K + 4G/3) / rho0)`` with ``K = rho0 c0^2``."""
    return np.sqrt((rho0 * c0**2 + 4.0 * shear_modulus / 3.0) / rho0)


def hugoniot_elastic_limit(rho0, c0, shear_modulus, yield_stress):
    """Longitudinal stress at yield in uniaxial strain, ``(K + 4G/3) Y / (2G)``."""
    return (rho0 * c0**2 + 4.0 * shear_modulus / 3.0) * yield_stress / (2.0 * shear_modulus)


@dataclass(frozen=True)
class Wave:
    """A steady wave running into a body at rest: its lab speed and the state behind it
    (particle velocity, longitudinal compressive stress ``-sigma_xx``, density, energy)."""

    speed: float
    u: float
    stress: float
    rho: float
    e: float


def _stress(row, rho, e):
    """``-sigma_xx`` of a material row in uniaxial-strain compression from rest.

    ``P`` is the solver's own EOS (docs/model.md section 3; the definition, not a numerical
    method); the deviator is the Jaumann rate integrated in uniaxial strain,
    ``-S_xx = (4G/3) ln(rho / rho0)``, held at ``2Y/3`` once yielded.
    """
    p = linear_us_up(rho, e, row)[0]
    return p + min(4.0 * row[SHEAR] / 3.0 * np.log(rho / row[RHO0]), 2.0 * row[YIELD] / 3.0)


def _jump(row, ahead, rho):
    """The Rankine-Hugoniot jump from state ``ahead`` to density ``rho`` (a Wave), or None
    beyond the jump's own compression limit.

    Energy ``e - e_a = (Sigma_a + Sigma) (1/rho_a - 1/rho) / 2`` with Sigma linear in e
    (the Mie-Grueneisen form) is solved exactly; then ``u - u_a = sqrt((Sigma - Sigma_a)
    (1/rho_a - 1/rho))`` and mass conservation gives the speed.
    """
    dv = 1.0 / ahead.rho - 1.0 / rho
    a = _stress(row, rho, 0.0)
    scale = max(abs(a) / rho, 1.0)  # an energy step of the size of a: no cancellation
    b = (_stress(row, rho, scale) - a) / scale
    denominator = 1.0 - 0.5 * b * dv
    if denominator <= 0.0:
        return None
    e = (ahead.e + 0.5 * (ahead.stress + a) * dv) / denominator
    stress = a + b * e
    if stress <= ahead.stress:
        return None
    u = ahead.u + np.sqrt((stress - ahead.stress) * dv)
    speed = (rho * u - ahead.rho * ahead.u) / (rho - ahead.rho)
    return Wave(speed, u, stress, rho, e)


def _to_velocity(row, ahead, u, hi):
    """The jump from ``ahead`` whose particle velocity is ``u`` (``ahead`` itself when
    ``u <= ahead.u``: no jump): bracketed on a coarse geometric grid of densities up to
    ``hi``, then found by brentq to rounding."""
    if u <= ahead.u:
        return ahead

    def jump(rho):
        w = _jump(row, ahead, rho)
        if w is None:
            raise ValueError(f"particle velocity {u:g} is beyond the jump's compression limit")
        return w

    def gap(rho):
        return jump(rho).u - u if rho > ahead.rho else ahead.u - u

    lo = ahead.rho
    for rho in ahead.rho * (hi / ahead.rho) ** np.linspace(0.0, 1.0, 65)[1:]:
        if gap(rho) >= 0.0:
            return jump(brentq(gap, lo, rho, xtol=1e-15 * lo, rtol=4.0 * np.finfo(float).eps))
        lo = rho
    raise ValueError(f"no jump reaches particle velocity {u:g} below density {hi:g}")


def _driven(row, u):
    """The waves, fastest first, that take a body of material ``row`` at rest to particle
    velocity ``u`` (in the frame of the body, moving into it).

    With strength (shear modulus G > 0 and a finite yield Y > 0) an elastic precursor takes
    it to yield (density ``rho0 exp(Y / 2G)``) and a plastic shock from there to ``u``;
    when ``u`` is reached elastically, one elastic shock; when the plastic shock would run
    as fast as the precursor or faster (overdriven), one shock from rest. Without strength,
    one shock. The linear ``sigma_HEL = (K + 4G/3) Y / (2G)`` of docs/model.md section 10 is
    the precursor's stress to first order in ``Y / 2G``.
    """
    rest = Wave(0.0, 0.0, 0.0, row[RHO0], 0.0)
    # the solver's compression guard s eta <= ETA_LIMIT, or eta <= 0.9 (10 rho0) without one
    hi = row[RHO0] / (1.0 - ETA_LIMIT / max(row[S], ETA_LIMIT / 0.9))
    if row[SHEAR] > 0.0 and 0.0 < row[YIELD] < np.inf:
        precursor = _jump(row, rest, row[RHO0] * np.exp(row[YIELD] / (2.0 * row[SHEAR])))
        if precursor.u < u:
            plastic = _to_velocity(row, precursor, u, hi)
            if plastic.speed < precursor.speed:
                return [precursor, plastic]
    return [_to_velocity(row, rest, u, hi)]


def mirror(waves, velocity):
    """The waves into a flyer moving at ``velocity``, from those into a target at rest."""
    return [Wave(velocity - w.speed, velocity - w.u, w.stress, w.rho, w.e) for w in waves]


def planar_impact(flyer_row, target_row, velocity):
    """(target waves, flyer waves), fastest first, of a flyer of material ``flyer_row``
    striking a target of ``target_row`` at rest at ``velocity``.

    Each side is :func:`_driven` from rest: the target to the interface velocity ``u``, the
    flyer in its own frame to ``velocity - u`` (then mirrored to the lab frame). ``u`` in
    (0, V) is where ``-sigma_xx`` behind the last wave is the same on both sides (brentq).
    Without strength this is the impedance match; for one material on itself ``u = V/2``.
    """
    def mismatch(u):
        return _driven(target_row, u)[-1].stress - _driven(flyer_row, velocity - u)[-1].stress

    u = brentq(mismatch, 0.0, velocity, xtol=1e-15 * velocity, rtol=4.0 * np.finfo(float).eps)
    return _driven(target_row, u), mirror(_driven(flyer_row, velocity - u), velocity)


def planar_fields(x, t, velocity, target_waves, flyer_waves):
    """Exact particle velocity and ``-sigma_xx`` at lab positions ``x`` (interface at 0 at
    t = 0, flyer on the left moving at ``velocity``, target at rest)."""
    x = np.asarray(x, dtype=float)
    u = np.where(x > 0.0, 0.0, velocity)
    stress = np.zeros_like(x)
    interface = target_waves[-1].u * t
    right = x >= interface
    for w in target_waves:  # fastest first: slower waves overwrite behind them
        behind = right & (x < w.speed * t)
        u[behind], stress[behind] = w.u, w.stress
    left = ~right
    for w in flyer_waves:  # fastest into the flyer (most negative lab speed) first
        behind = left & (x > w.speed * t)
        u[behind], stress[behind] = w.u, w.stress
    return u, stress
