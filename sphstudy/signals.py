"""SIGINT and SIGTERM: how a run, a study and a worker stop when they are told to.

A terminal's Ctrl-C sends SIGINT; SLURM (``scancel``, the end of a time limit), a Dask
worker's shutdown and most batch schedulers send SIGTERM before they kill. Both are
handled alike: a run finishes its step, writes a restart dump and raises
:class:`Interrupted`; the CLI then exits with ``128 + signal`` (130 for SIGINT, 143
for SIGTERM), the shell's convention for a process ended by that signal.

Importing this module never loads numba: a study's parent process uses it too.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["HANDLED", "Interrupted", "exit_code", "deferred", "raising"]

#: The signals that stop a run cleanly.
HANDLED = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """A run, a case or a study stopped by signal `signum` (a KeyboardInterrupt, so
    code that cleans up after Ctrl-C cleans up after SIGTERM too)."""

    def __init__(self, signum: int = signal.SIGINT):
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    def __reduce__(self):  # picklable: a worker process reports it to its parent
        return (type(self), (self.signum,))


def exit_code(exc: KeyboardInterrupt) -> int:
    """The exit status for a process stopped by `exc`: 128 + its signal."""
    return 128 + getattr(exc, "signum", signal.SIGINT)


def _installable() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def deferred() -> Iterator[dict[str, int | None]]:
    """Within the block, SIGINT and SIGTERM only set ``flag["signum"]``; the caller
    checks it at a safe point (the end of a step) and raises :class:`Interrupted`.

    Outside the main thread (a Dask worker's task) handlers cannot be installed and the
    flag never sets: such a run stops at its worker's death, and resumes from its last
    periodic dump.
    """
    flag: dict[str, int | None] = {"signum": None}
    if not _installable():
        yield flag
        return

    def handler(signum, frame):
        flag["signum"] = signum

    previous = {s: signal.signal(s, handler) for s in HANDLED}
    try:
        yield flag
    finally:
        for s, old in previous.items():
            signal.signal(s, old)


@contextmanager
def raising() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Interrupted` where the main thread is, as
    SIGINT raises KeyboardInterrupt (a study's parent, an idle pool worker)."""
    if not _installable():
        yield
        return

    def handler(signum, frame):
        raise Interrupted(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
