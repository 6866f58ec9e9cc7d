"""Every file the toolkit writes appears whole or not at all.

A file is written under a hidden temporary name in its own directory and renamed over
its destination (``os.replace`` is atomic on POSIX), so a crash, a kill or a full disk
leaves the previous file or none, never half of one. A write that fails (a read-only
folder, a full disk, a missing folder) is a :class:`WriteError` naming the file.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

__all__ = ["WriteError", "atomic_path", "write_bytes", "write_text", "write_with"]


class WriteError(OSError):
    """A file that could not be written; `str()` names it and says why."""

    def __init__(self, path: str | Path, reason: object):
        self.path = str(path)
        self.reason = getattr(reason, "strerror", None) or str(reason)
        super().__init__(f"cannot write {self.path}: {self.reason}")

    def __str__(self) -> str:
        return self.args[0]

    def __reduce__(self):  # picklable across worker processes
        return (type(self), (self.path, self.reason))


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed to ``path`` when the block
    ends without an exception, removed otherwise."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    except WriteError:
        raise
    except OSError as exc:
        raise WriteError(path, exc) from exc
    finally:
        with suppress(OSError):  # a folder that is gone, or not a folder
            tmp.unlink(missing_ok=True)


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_with(path: str | Path, write: Callable[[Path], object]) -> None:
    """Call ``write(tmp)`` to produce the file, then move it to ``path`` atomically."""
    with atomic_path(path) as tmp:
        write(tmp)
