"""Layout of the per-material parameter table the kernels read.

One row per material (the run's regions, in order): EOS parameters, then strength.
A fluid row has ``G = Y = 0``. Columns are named by the constants below.
"""

import numpy as np

RHO0, C0, S, GAMMA0, GAMMA1, PMIN, SHEAR, YIELD = range(8)
NCOLUMNS = 8


def material_row(*, rho0, c0, s, gamma0, gamma1, pmin, shear_modulus=0.0, yield_stress=0.0):
    """One table row from named parameters (keeps callers independent of the column order)."""
    row = np.zeros(NCOLUMNS)
    row[[RHO0, C0, S, GAMMA0, GAMMA1, PMIN, SHEAR, YIELD]] = (
        rho0, c0, s, gamma0, gamma1, pmin, shear_modulus, yield_stress)
    return row
