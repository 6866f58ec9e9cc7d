"""One run: scene building, the run loop, its recorders, its result file and restart dumps."""

from ..lazy import exports

__all__ = ["partial_path", "restart_path", "run"]
__getattr__, __dir__ = exports(__name__, {"partial_path": ".loop", "run": ".loop",
                                          "restart_path": ".restart"})
