"""Per-particle output variables (MODEL.md section 9), computed only when asked for.

Each function takes the state, the material table and the particle indices wanted (all
particles for a snapshot, one for a Lagrangian probe). Stress quantities are those of
the full 3D tensor: plane strain in 2D, uniaxial strain in 1D.
"""

import numpy as np

from . import eos
from .materials import SHEAR, YIELD

#: Output variables that need a deviatoric stress.
STRENGTH_VARIABLES = ("sqrt_J2", "stressd", "eps_equiv", "epsdot_equiv", "yield", "shear_modulus")
#: Components of ``stressd``, in output order.
STRESS_COMPONENTS = ("xx", "yy", "zz", "xy")


def eos_now(state, table, idx):
    """Pressure and c^2 of the state as it is (the rates saw the predicted state)."""
    p = np.empty(len(idx))
    csq = np.empty(len(idx))
    damage = state.damage[idx] if state.damage.shape[0] else state.damage
    eos.evaluate_eos(state.rho[idx], state.e[idx], state.mat[idx], table, p, csq, damage)
    return p, csq


def deviator3(state, idx):
    """Deviatoric stress components (xx, yy, zz, xy) of particles ``idx``, shape (n, 4)."""
    out = np.zeros((len(idx), 4))
    if not state.strength:
        return out
    s = state.S[idx]
    out[:, 0] = s[:, 0, 0]
    if s.shape[1] == 1:
        out[:, 1] = out[:, 2] = -0.5 * s[:, 0, 0]
    else:
        out[:, 1] = s[:, 1, 1]
        out[:, 2] = -(s[:, 0, 0] + s[:, 1, 1])
        out[:, 3] = s[:, 0, 1]
    return out


def _max_principal(p, d):
    """Largest eigenvalue of sigma = -P I + S (the in-plane block and sigma_zz)."""
    sxx, syy, szz, sxy = (d[:, k] - (p if k < 3 else 0.0) for k in range(4))
    mid = 0.5 * (sxx + syy)
    rad = np.sqrt((0.5 * (sxx - syy)) ** 2 + sxy**2)
    return np.maximum(mid + rad, szz)


def _equivalent_strain_rate(state, idx):
    """``sqrt(2/3 e':e')`` of the strain rate ``edot`` (3D deviator, ``edot_zz = 0``)."""
    g = state.grad[idx]
    if g.shape[0] == 0:
        return np.zeros(len(idx))
    e = 0.5 * (g + np.swapaxes(g, 1, 2))
    trace = np.trace(e, axis1=1, axis2=2)
    third = trace / 3.0
    # in-plane block minus third*I, plus the out-of-plane diagonal (-third each)
    sq = np.sum(e * e, axis=(1, 2)) - 2.0 * third * trace + 3.0 * third * third
    return np.sqrt(np.maximum(2.0 / 3.0 * sq, 0.0))


def particle_variables(state, table, names, idx):
    """Dict of the requested variables for particles ``idx``."""
    idx = np.asarray(idx)
    need_eos = {"pressure", "csq", "J1", "maxps", "sigma_th"} & set(names)
    p, csq = eos_now(state, table, idx) if need_eos else (None, None)
    need_dev = {"sqrt_J2", "stressd", "maxps", "sigma_th"} & set(names)
    dev = deviator3(state, idx) if need_dev else None
    out = {}
    for name in names:
        if name == "pressure":
            out[name] = p
        elif name == "csq":
            out[name] = csq
        elif name == "density":
            out[name] = state.rho[idx]
        elif name == "energy":
            out[name] = state.e[idx]
        elif name == "h":
            out[name] = state.h[idx]
        elif name == "nn_per_point":
            out[name] = state.nn[idx].astype(np.int32)
        elif name == "J1":
            out[name] = -3.0 * p
        elif name == "sqrt_J2":
            out[name] = np.sqrt(0.5 * (np.sum(dev[:, :3] ** 2, axis=1) + 2.0 * dev[:, 3] ** 2))
        elif name == "stressd":
            out[name] = dev
        elif name == "maxps":
            out[name] = _max_principal(p, dev)
        elif name == "sigma_th":
            out[name] = dev[:, 2] - p
        elif name == "eps_equiv":
            out[name] = state.eps_p[idx] if state.eps_p.shape[0] else np.zeros(len(idx))
        elif name == "epsdot_equiv":
            out[name] = _equivalent_strain_rate(state, idx)
        elif name == "yield":
            out[name] = table[state.mat[idx], YIELD]
        elif name == "damage":
            out[name] = state.damage[idx]
        elif name == "shear_modulus":
            out[name] = table[state.mat[idx], SHEAR]
        else:
            raise KeyError(f"no output variable {name!r}")
    return out
