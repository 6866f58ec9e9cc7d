"""One run: scene building, the run loop, its recorders, its result file and restart dumps."""

from .loop import partial_path, run
from .restart import restart_path

__all__ = ["partial_path", "restart_path", "run"]
