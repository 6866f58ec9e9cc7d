"""sphstudy: parameter studies of impacts on partially coupled objects with SPH.

The public face: :func:`load_spec` reads and validates a YAML run spec, :func:`run`
executes it and returns the result as an ``xarray.DataTree``.
"""

__version__ = "0.1.0"

from .errors import SpecError  # noqa: E402
from .loading import load_spec, parse_spec  # noqa: E402
from .runner import run  # noqa: E402

__all__ = ["SpecError", "load_spec", "parse_spec", "run", "__version__"]
