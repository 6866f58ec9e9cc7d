"""The cases of a study directory: where each case's files go and what state it is in.

``DIR/cases/<key>.nc`` is a case's result, ``<key>.failed.json`` the record of a case
that raised or whose worker died, ``<key>.progress.json`` how far a running case is
(removed when it ends), and the runner's unfinished result (``<key>.nc.part``) and
restart dump (``<key>.nc.restart``) sit beside the result while it runs. A case that
finishes leaves its result only (:meth:`CaseStore.tidy`). Every path is spelled here
only, and every file the store writes goes through :mod:`sphstudy.io.atomic`, so a
reader never sees half of one.

Importing this module never loads numba: collecting and reporting read case status.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from ..io.atomic import write_text
from ..variables import CASE as CASE_MEASURES

__all__ = ["CaseStore", "ProgressFile"]

_PROGRESS = ".progress.json"
_SUMMARY = ("status", "reason", "steps", "wall_time", "particle_steps_per_second", "end_time")


class ProgressFile:
    """Runner progress callback writing ``{"t", "max_time", "step"}`` at most twice a
    second (a study's progress display polls it); removed when its ``with`` block ends."""

    def __init__(self, path: Path):
        self.path = path
        self.last = 0.0

    def __call__(self, state: Any, max_time: float) -> None:
        now = time.monotonic()
        if now - self.last < 0.5:
            return
        self.last = now
        write_text(self.path, json.dumps({"t": state.t, "max_time": max_time, "step": state.step}))

    def __enter__(self) -> ProgressFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.path.unlink(missing_ok=True)


class CaseStore:
    """The ``cases/`` folder of the study directory `directory`."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.cases = self.directory / "cases"

    def create(self) -> None:
        self.cases.mkdir(parents=True, exist_ok=True)

    def result_path(self, key: str) -> Path:
        return self.cases / f"{key}.nc"

    def failure_path(self, key: str) -> Path:
        return self.cases / f"{key}.failed.json"

    def progress_path(self, key: str) -> Path:
        return self.cases / f"{key}{_PROGRESS}"

    def restart_path(self, key: str) -> Path:
        """The runner's restart dump of case `key` (the runner owns that name)."""
        from ..runner import restart_path  # imports numba: only for running cases

        return restart_path(self.result_path(key))

    def tidy(self, key: str) -> None:
        """Remove what a finished case no longer needs: its failure record, its progress
        file and the temporaries of writes that a killed worker left half-done."""
        self.failure_path(key).unlink(missing_ok=True)
        self.progress_path(key).unlink(missing_ok=True)
        for stale in self.cases.glob(f".{key}.*.tmp"):
            stale.unlink(missing_ok=True)

    def read_status(self, key: str) -> dict[str, Any] | None:
        """The summary attrs of the finished case `key`, or None if its result file is
        missing or unreadable (a later run redoes it)."""
        path = self.result_path(key)
        if not path.is_file():
            return None
        try:
            import netCDF4

            with netCDF4.Dataset(path) as ds:
                attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
                if "history" not in ds.groups:
                    return None
        except Exception:
            return None
        if "status" not in attrs:
            return None
        out = {k: attrs.get(k) for k in _SUMMARY}
        out.update({k: attrs[k] for k in CASE_MEASURES if k in attrs})
        out["status"] = str(out["status"])
        return out

    def outcome(self, key: str) -> dict[str, Any]:
        """The status of case `key`: its result's summary, its failure, or missing."""
        status = self.read_status(key)
        if status is not None:
            return status
        failed = self.failure_path(key)
        if failed.is_file():
            try:
                record = json.loads(failed.read_text(encoding="utf-8"))
                return {"status": "failed", "reason": str(record.get("reason", ""))}
            except (OSError, ValueError):
                pass
        return {"status": "missing", "reason": "the case has not run (or did not finish)"}

    def record_failure(self, key: str, reason: str, traceback: str | None = None) -> None:
        """Write the failure record of case `key` (kept until the case succeeds)."""
        record = {"status": "failed", "reason": reason}
        if traceback is not None:
            record["traceback"] = traceback
        write_text(self.failure_path(key), json.dumps(record, indent=2))

    def progress_writer(self, key: str) -> ProgressFile:
        return ProgressFile(self.progress_path(key))

    def running(self) -> dict[str, float]:
        """Fraction of simulated time done by each case running now."""
        out = {}
        for path in sorted(self.cases.glob(f"*{_PROGRESS}")):
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
                out[path.name.removesuffix(_PROGRESS)] = data["t"] / data["max_time"]
            except (OSError, ValueError, KeyError, ZeroDivisionError):
                continue  # just removed, or being replaced
        return out

    def clear(self, key: str) -> None:
        """Make a forced rerun of case `key` start from t = 0; its old result stays
        until the new one replaces it."""
        self.restart_path(key).unlink(missing_ok=True)
