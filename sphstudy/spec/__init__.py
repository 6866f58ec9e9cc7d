"""Run specs: pydantic models, YAML loading and the errors they raise.

A run spec is validated once, here; everything after it (scene, run, study) takes a
valid :class:`RunSpec` and never checks its fields again.
"""

from .errors import SpecError
from .loading import dump_spec, load_spec, load_yaml, parse_spec
from .coupling import CouplingTable
from .models import MAX_GROUPS, MAX_PARTICLES, VARIABLES, RunSpec

__all__ = ["MAX_GROUPS", "MAX_PARTICLES", "VARIABLES", "CouplingTable", "RunSpec", "SpecError",
           "dump_spec", "load_spec", "load_yaml", "parse_spec"]
