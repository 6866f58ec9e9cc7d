"""One run: scene building, the run loop, its recorders, its result file and restart dumps."""

from .loop import run
from .restart import restart_path

__all__ = ["restart_path", "run"]
