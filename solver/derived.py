"""Per-particle output variables (docs/model.md section 9), computed only when asked for.

One function per variable, each taking a :class:`Fields` of the particles wanted (all of
them for a snapshot, one for a Lagrangian probe), which computes the pressure and the
deviator once for all the variables that need them. Which output variable a function
computes is declared with the variable (``sphstudy.variables``). Stress quantities are
those of the full 3D tensor: plane strain in 2D, uniaxial strain in 1D.
"""

from functools import cached_property

import numpy as np

from . import eos
from .materials import SHEAR, YIELD

def stress_components(dim):
    """Components of ``stressd``, in output order: the whole symmetric tensor in 3D; in
    1D and 2D the four that are not zero (``xz = yz = 0``)."""
    return ("xx", "yy", "zz", "xy", "yz", "xz") if dim == 3 else ("xx", "yy", "zz", "xy")


def eos_now(state, table, idx):
    """Pressure and c^2 of the state as it is (the rates saw the predicted state)."""
    p = np.empty(len(idx))
    csq = np.empty(len(idx))
    damage = state.damage[idx] if state.damage.shape[0] else state.damage
    eos.evaluate_eos(state.rho[idx], state.e[idx], state.mat[idx], table, p, csq, damage)
    return p, csq


def deviator_components(state, idx):
    """Deviatoric stress components of particles ``idx`` in the order of
    :func:`stress_components`, shape (n, 4) or, in 3D, (n, 6)."""
    dim = state.x.shape[1]
    out = np.zeros((len(idx), len(stress_components(dim))))
    if not state.strength:
        return out
    s = state.S[idx]
    out[:, 0] = s[:, 0, 0]
    if dim == 1:
        out[:, 1] = out[:, 2] = -0.5 * s[:, 0, 0]
    elif dim == 2:
        out[:, 1] = s[:, 1, 1]
        out[:, 2] = -(s[:, 0, 0] + s[:, 1, 1])
        out[:, 3] = s[:, 0, 1]
    else:
        out[:, 1:] = s[:, (1, 2, 0, 1, 0), (1, 2, 1, 2, 2)]
    return out


def _max_principal(p, d):
    """Largest eigenvalue of sigma = -P I + S (in 2D, of the in-plane block and sigma_zz)."""
    if d.shape[1] == 6:
        xx, yy, zz, xy, yz, xz = d.T
        sigma = np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1),
                          np.stack([xz, yz, zz], -1)], -2)
        sigma[:, (0, 1, 2), (0, 1, 2)] -= p[:, None]
        return np.linalg.eigvalsh(sigma)[:, -1]
    sxx, syy, szz, sxy = (d[:, k] - (p if k < 3 else 0.0) for k in range(4))
    mid = 0.5 * (sxx + syy)
    rad = np.sqrt((0.5 * (sxx - syy)) ** 2 + sxy**2)
    return np.maximum(mid + rad, szz)


def _equivalent_strain_rate(state, idx):
    """``sqrt(2/3 e':e')`` of the strain rate ``edot`` (3D deviator; ``edot_zz = 0`` in 1D
    and 2D)."""
    g = state.grad[idx]
    if g.shape[0] == 0:
        return np.zeros(len(idx))
    e = 0.5 * (g + np.swapaxes(g, 1, 2))
    trace = np.trace(e, axis1=1, axis2=2)
    third = trace / 3.0
    # the dim x dim block minus third*I, plus the diagonal beyond dim (-third each)
    sq = np.sum(e * e, axis=(1, 2)) - 2.0 * third * trace + 3.0 * third * third
    return np.sqrt(np.maximum(2.0 / 3.0 * sq, 0.0))


class Fields:
    """Particles ``idx`` of a state, with the quantities several variables share."""

    def __init__(self, state, table, idx):
        self.state, self.table, self.idx = state, table, np.asarray(idx)

    @cached_property
    def _eos(self):
        return eos_now(self.state, self.table, self.idx)

    @property
    def p(self):
        return self._eos[0]

    @cached_property
    def dev(self):
        return deviator_components(self.state, self.idx)


def pressure(f):
    return f.p


def csq(f):
    return f._eos[1]


def density(f):
    return f.state.rho[f.idx]


def energy(f):
    return f.state.e[f.idx]


def smoothing_length(f):
    return f.state.h[f.idx]


def neighbour_count(f):
    return f.state.nn[f.idx].astype(np.int32)


def first_invariant(f):
    return -3.0 * f.p


def sqrt_second_invariant(f):
    d = f.dev
    return np.sqrt(0.5 * (np.sum(d[:, :3] ** 2, axis=1) + 2.0 * np.sum(d[:, 3:] ** 2, axis=1)))


def deviator(f):
    return f.dev


def max_principal_stress(f):
    return _max_principal(f.p, f.dev)


def out_of_plane_stress(f):
    return f.dev[:, 2] - f.p


def plastic_strain(f):
    s = f.state
    return s.eps_p[f.idx] if s.eps_p.shape[0] else np.zeros(len(f.idx))


def equivalent_strain_rate(f):
    return _equivalent_strain_rate(f.state, f.idx)


def yield_stress(f):
    return f.table[f.state.mat[f.idx], YIELD]


def shear_modulus(f):
    return f.table[f.state.mat[f.idx], SHEAR]


def damage(f):
    return f.state.damage[f.idx]


#: The functions by name (what an output variable's ``compute`` refers to).
COMPUTE = {fn.__name__: fn for fn in (
    pressure, csq, density, energy, smoothing_length, neighbour_count, first_invariant,
    sqrt_second_invariant, deviator, max_principal_stress, out_of_plane_stress,
    plastic_strain, equivalent_strain_rate, yield_stress, shear_modulus, damage)}


def particle_variables(state, table, functions, idx):
    """``{name: values}`` for particles ``idx``; ``functions`` maps each output name to
    the name of its function in :data:`COMPUTE`."""
    fields = Fields(state, table, idx)
    return {name: COMPUTE[fn](fields) for name, fn in functions.items()}
