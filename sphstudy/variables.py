"""Metadata of every output variable: quantity kind (for units) and long name.

Declared once, here, so that every file the toolkit writes is self-describing.
"""

PARTICLE = {
    "position": ("length", "particle position"),
    "velocity": ("velocity", "particle velocity"),
    "region": ("1", "region index of the particle"),
    "group": ("1", "group index of the particle (-1: in no group)"),
    "csq": ("velocity_squared", "squared bulk sound speed"),
    "nn_per_point": ("1", "number of neighbours within the kernel support"),
    "J1": ("pressure", "first stress invariant tr(sigma)"),
    "sqrt_J2": ("pressure", "square root of the second deviatoric stress invariant"),
    "maxps": ("pressure", "maximum principal stress (tension positive)"),
    "eps_equiv": ("1", "equivalent plastic strain"),
    "epsdot_equiv": ("rate", "equivalent strain rate sqrt(2/3 e':e')"),
    "yield": ("pressure", "yield stress"),
    "shear_modulus": ("pressure", "shear modulus"),
    "stressd": ("pressure", "deviatoric stress components"),
    "sigma_th": ("pressure", "out-of-plane (hoop in axisymmetry) stress sigma_zz"),
    "pressure": ("pressure", "pressure"),
    "density": ("density", "mass density"),
    "energy": ("specific_energy", "specific internal energy"),
    "damage": ("1", "damage (1: failed)"),
    "h": ("length", "smoothing length"),
}

HISTORY = {
    "dt": ("time", "time step"),
    "step": ("1", "step number"),
    "wall_time": ("wall_time", "wall-clock time since the start of the run"),
    "total_mass": ("mass", "total mass"),
    "total_momentum": ("momentum", "total momentum"),
    "kinetic_energy": ("energy", "total kinetic energy"),
    "internal_energy": ("energy", "total internal energy"),
    "total_energy": ("energy", "total energy"),
    "region_mass": ("mass", "mass of the region"),
    "region_center_of_mass": ("length", "centre of mass of the region"),
    "region_momentum": ("momentum", "momentum of the region"),
    "region_kinetic_energy": ("energy", "kinetic energy of the region"),
    "eos_limited": ("1", "cumulative count of EOS evaluations held below the Hugoniot singularity"),
}

#: Per group pair (and per group) interface diagnostics, recorded when a scene has groups.
INTERFACE = {
    "group_center_of_mass": ("length", "centre of mass of the group"),
    "group_velocity": ("velocity", "centre-of-mass velocity of the group"),
    "interface_gap": ("length", "mean gap between the facing particles, change since t = 0"),
    "com_distance": ("length", "distance between the groups' centres of mass"),
    "com_separation": ("length", "change of the centre-of-mass distance since t = 0"),
    "interface_pairs": ("1", "neighbour pairs across the groups, by kind (see count)"),
    "interface_coupled_fraction": ("1", "cross-group neighbour pairs not cut, relative to t = 0"),
}
#: Labels of the ``count`` dimension of ``interface_pairs``.
PAIR_COUNTS = ("neighbours", "in_tension", "cut", "partial")
