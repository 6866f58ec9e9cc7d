"""The numba SPH core: arrays in, arrays out (no pydantic, no xarray).

This façade is what ``sphstudy`` uses; the modules behind it are the solver's own.
A run is a :class:`State` (per-particle arrays sized for the physics in use), a material
table (one row per region, ``material_row``), :class:`Numerics`, and a
:class:`PairCoupling`; :class:`Simulation` advances it. ``derived`` and ``diagnostics``
compute outputs from a state.
"""

from . import derived, diagnostics, materials
from .coupling import CROSS, CUT, NSTATS, PAIR_COUNTS, TENSION_CODES, PairCoupling
from .eos import ETA_LIMIT, linear_us_up
from .kernels import KERNEL_CODES, SUPPORT
from .materials import material_row
from .simulation import Numerics, Simulation, State

__all__ = ["CROSS", "CUT", "ETA_LIMIT", "KERNEL_CODES", "NSTATS", "PAIR_COUNTS", "SUPPORT",
           "TENSION_CODES", "Numerics", "PairCoupling", "Simulation", "State", "derived",
           "diagnostics", "linear_us_up", "material_row", "materials"]
