"""Exact references the verification compares against (MODEL.md section 10).

Planar impact of two linear Us-Up Hugoniots (the impedance match) and the elastic
precursor of an elastic-perfectly-plastic solid in uniaxial strain.
"""

from dataclasses import dataclass

import numpy as np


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
