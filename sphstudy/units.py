"""Unit strings of the two supported unit systems (docs/model.md section 1).

The solver is unit-agnostic; these only label the outputs. A quantity kind is mapped to
the unit its numbers carry when the spec's inputs are in that system.
"""

UNITS = {
    "cgs": {
        "1": "1", "time": "s", "length": "cm", "mass": "g", "density": "g cm-3",
        "velocity": "cm s-1", "acceleration": "cm s-2", "pressure": "dyn cm-2",
        "specific_energy": "erg g-1", "energy": "erg", "momentum": "g cm s-1",
        "velocity_squared": "cm2 s-2", "rate": "s-1", "wall_time": "s",
    },
    "si": {
        "1": "1", "time": "s", "length": "m", "mass": "kg", "density": "kg m-3",
        "velocity": "m s-1", "acceleration": "m s-2", "pressure": "Pa",
        "specific_energy": "J kg-1", "energy": "J", "momentum": "kg m s-1",
        "velocity_squared": "m2 s-2", "rate": "s-1", "wall_time": "s",
    },
}


def unit(system, quantity):
    """The unit string of ``quantity`` in ``system`` (``cgs`` or ``si``)."""
    return UNITS[system][quantity]
