"""One run: scene building, the run loop, its recorders and its result file."""

from .loop import restart_path, run

__all__ = ["restart_path", "run"]
