"""Running a study's cases: one worker function, a local process pool or a Dask cluster.

Each unique case runs :func:`sphstudy.runner.run` in a worker process and writes
``DIR/cases/<key>.nc``; a case that raises writes ``DIR/cases/<key>.failed.json``
instead. A later run skips every case whose file opens with a ``status`` attribute
(``force`` redoes all), so an interrupted study loses at most its unfinished cases.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field as dc_field
from pathlib import Path
from typing import Any

import multiprocessing

from ..spec import RunSpec, SpecError, parse_spec
from ..variables import CASE as CASE_MEASURES
from .expand import Study


def case_path(directory: str | Path, key: str) -> Path:
    """Where the result of case `key` goes in a study directory."""
    return Path(directory) / "cases" / f"{key}.nc"


def failed_path(directory: str | Path, key: str) -> Path:
    """Where the failure record of case `key` goes (a case that raised)."""
    return Path(directory) / "cases" / f"{key}.failed.json"


def read_case_status(path: str | Path) -> dict[str, Any] | None:
    """The summary attrs of a finished case file, or None if it is missing or unreadable."""
    path = Path(path)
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
    out = {k: attrs.get(k) for k in ("status", "reason", "steps", "wall_time",
                                     "particle_steps_per_second", "end_time")}
    out.update({k: attrs[k] for k in CASE_MEASURES if k in attrs})
    out["status"] = str(out["status"])
    return out


def progress_path(output: Path) -> Path:
    """Where a running case reports how far it is (removed when the case ends)."""
    return output.with_name(output.stem + ".progress.json")


class _ProgressFile:
    """Runner progress callback writing ``{"t", "max_time", "step"}`` at most twice a second."""

    def __init__(self, path: Path):
        self.path = path
        self.last = 0.0

    def __call__(self, state: Any, max_time: float) -> None:
        now = time.monotonic()
        if now - self.last < 0.5:
            return
        self.last = now
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"t": state.t, "max_time": max_time, "step": state.step}))
        os.replace(tmp, self.path)


def running_cases(directory: str | Path) -> dict[str, float]:
    """Fraction of simulated time done by each case running now (from its progress file)."""
    out = {}
    for path in sorted((Path(directory) / "cases").glob("*.progress.json")):
        try:
            data = json.loads(path.read_text())
            out[path.name.split(".")[0]] = data["t"] / data["max_time"]
        except (OSError, ValueError, KeyError, ZeroDivisionError):
            continue  # just removed, or being replaced
    return out


def run_case(spec_data: str, output: str) -> dict[str, Any]:
    """Worker function: run the case whose run-spec mapping is the JSON text
    `spec_data` to `output`; never raises (a failure is returned).

    An exception is recorded beside `output` as ``<key>.failed.json``; an unstable run
    keeps its result file (status ``unstable``).
    """
    from ..runner import restart_path, run

    output_path = Path(output)
    failed = output_path.with_name(output_path.stem + ".failed.json")
    running = progress_path(output_path)
    report = _ProgressFile(running)
    try:
        spec = parse_spec(json.loads(spec_data))
        resume = restart_path(output_path).exists()
        try:
            tree = run(spec, output_path, overwrite=True, resume=resume, progress=report,
                       command=["sphstudy", "study", f"case {output_path.stem}"])
        except SpecError:
            if not resume:
                raise
            restart_path(output_path).unlink(missing_ok=True)  # a dump we cannot use
            tree = run(spec, output_path, overwrite=True, progress=report,
                       command=["sphstudy", "study", f"case {output_path.stem}"])
        running.unlink(missing_ok=True)
        failed.unlink(missing_ok=True)
        a = tree.attrs
        return {"status": str(a["status"]), "reason": str(a["reason"]), "steps": int(a["steps"]),
                "wall_time": float(a["wall_time"]),
                "particle_steps_per_second": float(a["particle_steps_per_second"])}
    except BaseException as exc:  # noqa: BLE001 -- any failure is the case's result
        if isinstance(exc, KeyboardInterrupt):
            raise
        running.unlink(missing_ok=True)
        reason = f"{type(exc).__name__}: {exc}"
        record = {"status": "failed", "reason": reason, "traceback": traceback.format_exc()}
        tmp = failed.with_name(f".{failed.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(record, indent=2), encoding="utf-8")
        os.replace(tmp, failed)
        return {"status": "failed", "reason": reason}


def _set_numba_threads(value: str | None) -> str | None:
    previous = os.environ.get("NUMBA_NUM_THREADS")
    if value is None:
        os.environ.pop("NUMBA_NUM_THREADS", None)
    else:
        os.environ["NUMBA_NUM_THREADS"] = value
    return previous


@dataclass
class StudyOutcome:
    """What a study run did: counts, per-key results and the dataset path."""

    ran: int = 0
    skipped: int = 0
    failed: int = 0
    unstable: int = 0
    results: dict[str, dict[str, Any]] = dc_field(default_factory=dict)
    dataset: Path | None = None

    @property
    def total(self) -> int:
        return len(self.results)


def run_study(
    study: Study,
    directory: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: Callable[[int, int, str, dict[str, Any]], None] | None = None,
    collect: bool = True,
    command: list[str] | None = None,
) -> StudyOutcome:
    """Run every unique case of `study` into `directory` and collect ``study.nc``.

    `workers` processes in a local pool (default ``os.cpu_count()``; each gets
    ``NUMBA_NUM_THREADS=1`` when there is more than one), or the Dask cluster at
    `scheduler`. Finished cases are skipped unless `force`. `progress(done, total, key,
    result)` is called as each case finishes (skipped ones first).
    """
    directory = Path(directory)
    (directory / "cases").mkdir(parents=True, exist_ok=True)
    unique = study.unique()
    outcome = StudyOutcome()
    todo: dict[str, RunSpec] = {}
    total = len(unique)
    done = 0
    for key, spec in unique.items():
        status = None if force else read_case_status(case_path(directory, key))
        if status is not None:
            outcome.skipped += 1
            outcome.results[key] = status
            done += 1
            if progress:
                progress(done, total, key, status)
        else:
            if force:
                from ..runner import restart_path

                restart_path(case_path(directory, key)).unlink(missing_ok=True)
            todo[key] = spec

    def finished(key: str, result: dict[str, Any]) -> None:
        nonlocal done
        done += 1
        outcome.ran += 1
        outcome.results[key] = result
        if progress:
            progress(done, total, key, result)

    if todo:
        firsts = study.unique_cases()
        jobs = {key: (json.dumps(firsts[key].data), str(case_path(directory, key))) for key in todo}
        if scheduler:
            _run_dask(scheduler, jobs, finished)
        else:
            _run_pool(workers, jobs, finished)
    for result in outcome.results.values():
        outcome.failed += result["status"] == "failed"
        outcome.unstable += result["status"] == "unstable"
    outcome.results = {key: outcome.results[key] for key in unique}
    if collect:
        from .collect import write_study_dataset

        outcome.dataset = write_study_dataset(study, directory, command=command)
    return outcome


def _run_pool(workers: int | None, jobs: dict[str, tuple[str, str]], finished) -> None:
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    # Spawned workers start a fresh interpreter, so numba reads NUMBA_NUM_THREADS at import.
    previous = _set_numba_threads("1") if workers > 1 else os.environ.get("NUMBA_NUM_THREADS")
    try:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(run_case, *args): key for key, args in jobs.items()}
            try:
                for future in as_completed(futures):
                    key = futures[future]
                    try:
                        result = future.result()
                    except Exception as exc:  # the worker process itself died
                        result = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
                        _record_failure(jobs[key][1], result["reason"])
                    finished(key, result)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    finally:
        _set_numba_threads(previous)


def _record_failure(output: str, reason: str) -> None:
    failed = Path(output).with_name(Path(output).stem + ".failed.json")
    failed.write_text(json.dumps({"status": "failed", "reason": reason}, indent=2),
                      encoding="utf-8")


def _run_dask(address: str, jobs: dict[str, tuple[str, str]], finished) -> None:
    from distributed import Client, as_completed as dask_completed

    with Client(address) as client:
        futures = {client.submit(run_case, *args, key=f"sphstudy-case-{key}", pure=False): key
                   for key, args in jobs.items()}
        for future in dask_completed(list(futures)):
            key = futures[future]
            try:
                result = future.result()
            except Exception as exc:
                result = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
                _record_failure(jobs[key][1], result["reason"])
            finished(key, result)


def case_outcome(directory: str | Path, key: str) -> dict[str, Any]:
    """The status of case `key` in `directory`: its result file's summary, or its failure."""
    status = read_case_status(case_path(directory, key))
    if status is not None:
        return status
    failed = failed_path(directory, key)
    if failed.is_file():
        try:
            record = json.loads(failed.read_text(encoding="utf-8"))
            return {"status": "failed", "reason": str(record.get("reason", ""))}
        except (OSError, ValueError):
            pass
    return {"status": "missing", "reason": "the case has not run (or did not finish)"}



