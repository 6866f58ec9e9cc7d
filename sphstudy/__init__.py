"""sphstudy: parameter studies of impacts on partially coupled objects with SPH.

The public face: :func:`load_spec` reads and validates a YAML run spec, :func:`run`
executes it and returns the result as an ``xarray.DataTree``. ``run`` is imported on
first use, so that reading specs, studies and results never loads the numba solver.
"""

__version__ = "0.1.0"

from .lazy import exports  # noqa: E402
from .spec import SpecError, load_spec, parse_spec  # noqa: E402

__all__ = ["SpecError", "load_spec", "parse_spec", "run", "__version__"]
__getattr__, __dir__ = exports(__name__, {"run": ".runner.loop"})
