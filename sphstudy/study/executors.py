"""Running a study's cases: one worker function and one loop, fed by a local process
pool or a Dask cluster.

Each unique case runs :func:`sphstudy.runner.run` in a worker process and writes its
result through the :class:`~.store.CaseStore`; a case that raises, or whose worker dies,
leaves a failure record instead. A later run skips every case whose result opens with a
``status`` attribute (``force`` redoes all), so an interrupted study loses at most its
unfinished cases.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field as dc_field
from pathlib import Path
from typing import Any

from ..spec import SpecError, parse_spec
from .collect import write_study_dataset
from .expand import Study
from .store import CaseStore

#: ``submit(key, fn, *args)``: a future (concurrent.futures or Dask) of ``fn(*args)``.
Submit = Callable[..., Any]
#: ``completed(futures)``: the futures given, each as it finishes.
AsCompleted = Callable[[list[Any]], Iterable[Any]]
#: Called with each case's key and result as it finishes.
Finished = Callable[[str, dict[str, Any]], None]


def run_case(spec_data: str, directory: str, key: str) -> dict[str, Any]:
    """Worker function: run case `key`, whose run-spec mapping is the JSON text
    `spec_data`, into the study directory `directory`; never raises (a failure is
    recorded and returned) except on KeyboardInterrupt.

    An unstable run keeps its result file (status ``unstable``).
    """
    from ..runner import run  # here, not at the top: loading a study must not load numba

    store = CaseStore(directory)
    output, restart = store.partial_path(key), store.restart_path(key)
    command = ["sphstudy", "study", f"case {key}"]
    try:
        with store.progress_writer(key) as report:
            spec = parse_spec(json.loads(spec_data))
            resume = restart.exists()
            try:
                tree = run(spec, output, overwrite=True, resume=resume, progress=report,
                           command=command)
            except SpecError:
                if not resume:
                    raise
                restart.unlink(missing_ok=True)  # a dump we cannot use
                tree = run(spec, output, overwrite=True, progress=report, command=command)
        with tree:  # read lazily from `output`: closed before the rename
            a = dict(tree.attrs)
        os.replace(output, store.result_path(key))
        store.failure_path(key).unlink(missing_ok=True)
        return {"status": str(a["status"]), "reason": str(a["reason"]),
                "steps": int(a["steps"]), "wall_time": float(a["wall_time"]),
                "particle_steps_per_second": float(a["particle_steps_per_second"])}
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 -- any failure is the case's result
        reason = f"{type(exc).__name__}: {exc}"
        store.record_failure(key, reason, traceback.format_exc())
        return {"status": "failed", "reason": reason}


def run_cases(submit: Submit, completed: AsCompleted, store: CaseStore,
              jobs: dict[str, str], finished: Finished) -> None:
    """Submit :func:`run_case` for each ``key: spec JSON`` of `jobs` and report each
    result to `finished` as it comes; the one loop of the pool and of Dask.

    A future that raises (the worker process died) is recorded as a failure. On an
    interruption the cases not yet started are cancelled.
    """
    futures = {submit(key, run_case, spec_data, str(store.directory), key): key
               for key, spec_data in jobs.items()}
    try:
        for future in completed(list(futures)):
            key = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the worker process itself died
                result = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
                store.record_failure(key, result["reason"])
            finished(key, result)
    except BaseException:
        for future in futures:
            future.cancel()
        raise


def _run_pool(workers: int | None, store: CaseStore, jobs: dict[str, str],
              finished: Finished) -> None:
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    # Spawned workers start a fresh interpreter, so numba reads NUMBA_NUM_THREADS at import.
    previous = _set_numba_threads("1") if workers > 1 else os.environ.get("NUMBA_NUM_THREADS")
    try:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            run_cases(lambda key, fn, *args: pool.submit(fn, *args), as_completed,
                      store, jobs, finished)
    finally:
        _set_numba_threads(previous)


def _run_dask(address: str, store: CaseStore, jobs: dict[str, str],
              finished: Finished) -> None:
    from distributed import Client, as_completed as dask_completed

    with Client(address) as client:
        run_cases(lambda key, fn, *args: client.submit(fn, *args, key=f"sphstudy-case-{key}",
                                                       pure=False),
                  dask_completed, store, jobs, finished)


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
    store = CaseStore(directory)
    store.create()
    unique = study.unique()
    outcome = StudyOutcome()
    todo: list[str] = []
    total = len(unique)
    done = 0
    for key in unique:
        status = None if force else store.read_status(key)
        if status is not None:
            outcome.skipped += 1
            outcome.results[key] = status
            done += 1
            if progress:
                progress(done, total, key, status)
        else:
            if force:
                store.clear(key)
            todo.append(key)

    def finished(key: str, result: dict[str, Any]) -> None:
        nonlocal done
        done += 1
        outcome.ran += 1
        outcome.results[key] = result
        if progress:
            progress(done, total, key, result)

    if todo:
        firsts = study.unique_cases()
        jobs = {key: json.dumps(firsts[key].data) for key in todo}
        if scheduler:
            _run_dask(scheduler, store, jobs, finished)
        else:
            _run_pool(workers, store, jobs, finished)
    for result in outcome.results.values():
        outcome.failed += result["status"] == "failed"
        outcome.unstable += result["status"] == "unstable"
    outcome.results = {key: outcome.results[key] for key in unique}
    if collect:
        outcome.dataset = write_study_dataset(study, directory, command=command)
    return outcome
