"""sphstudy: parameter studies of impacts on partially coupled objects with SPH.

The public face: :func:`load_spec` reads and validates a YAML run spec, :func:`run`
executes it and returns the result as an ``xarray.DataTree``. ``run`` is imported on
first use, so that reading specs, studies and results never loads the numba solver.
"""

__version__ = "0.1.0"

from .spec import SpecError, load_spec, parse_spec  # noqa: E402

__all__ = ["SpecError", "load_spec", "parse_spec", "run", "__version__"]


def __getattr__(name):
    if name == "run":
        from .runner import run

        return run
    raise AttributeError(f"module 'sphstudy' has no attribute {name!r}")
