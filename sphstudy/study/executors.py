"""Running cases: one worker function, one loop and one batch function, fed by a local
process pool or a Dask cluster.

Each case runs :func:`sphstudy.runner.run` in a worker process and writes its result
through the :class:`~.store.CaseStore`; a case that raises, or whose worker dies twice
(:mod:`.pool`; on Dask, as often as the scheduler's ``allowed-failures``), leaves a
failure record instead, and the other cases go on. :func:`run_batch` skips every case
whose result opens with a ``status`` attribute (``force`` redoes all), so an
interrupted study or fit loses at most its unfinished cases, and those resume from
their restart dumps. An :class:`Executor` stays open across batches, so a fit can send
one evaluation at a time from several threads to the same workers.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import as_completed
from dataclasses import dataclass, field as dc_field
from pathlib import Path
from typing import Any

from ..spec import SpecError, parse_spec
from .collect import write_study_dataset
from .expand import Study
from .pool import Pool
from .store import CaseStore

#: ``submit(key, fn, *args)``: a future (concurrent.futures or Dask) of ``fn(*args)``.
Submit = Callable[..., Any]
#: ``completed(futures)``: the futures given, each as it finishes.
AsCompleted = Callable[[list[Any]], Iterable[Any]]
#: Called with each case's key and result as it finishes.
Finished = Callable[[str, dict[str, Any]], None]


def run_case(spec_data: str, directory: str, key: str) -> dict[str, Any]:
    """Worker function: run case `key`, whose run-spec mapping is the JSON text
    `spec_data`, into the study directory `directory`, resuming its restart dump if
    there is one; never raises (a failure is recorded and returned) except on
    KeyboardInterrupt or SIGTERM (:class:`~sphstudy.signals.Interrupted`), which leave
    the dump for the next attempt.

    An unstable run keeps its result file (status ``unstable``).
    """
    from ..runner.loop import run_to_file  # here: loading a study must not load numba

    store = CaseStore(directory)
    output, restart = store.result_path(key), store.restart_path(key)
    command = ["sphstudy", "study", f"case {key}"]
    try:
        with store.progress_writer(key) as report:
            spec = parse_spec(json.loads(spec_data))
            resume = restart.exists()
            try:
                a = run_to_file(spec, output, overwrite=True, resume=resume, progress=report,
                                command=command)
            except SpecError:
                if not resume:
                    raise
                restart.unlink(missing_ok=True)  # a dump we cannot use
                a = run_to_file(spec, output, overwrite=True, progress=report, command=command)
        store.tidy(key)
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

    A future that raises (its worker process died, and its retry too) is recorded as a
    failure. On an interruption the cases not yet started are cancelled.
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
                store.progress_path(key).unlink(missing_ok=True)
            finished(key, result)
    except BaseException:
        for future in futures:
            future.cancel()
        raise


class Executor:
    """Where cases run: a local :class:`~.pool.Pool` of `workers` processes (default
    ``os.cpu_count()``; each gets ``NUMBA_NUM_THREADS=1`` when more than one is asked for,
    however few cases are left)
    or the Dask cluster at `scheduler`. Opened at the first batch that has cases to run,
    with at most `size` workers (default: that batch's cases), and closed when its
    ``with`` block ends: a block left by SIGINT or SIGTERM passes the signal on to the
    busy workers and waits for their dumps. Batches may come from several threads at
    once. HDF5 is not thread-safe, so every thread reading case files holds
    :attr:`reading` meanwhile."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 size: int | None = None):
        self.workers, self.scheduler, self.size = workers, scheduler, size
        self.submit: Submit | None = None
        self.completed: AsCompleted | None = None
        self.reading = threading.RLock()
        self._lock = threading.Lock()
        self._close: Callable[[int | None], None] | None = None

    def open(self, jobs: int) -> None:
        """Start the pool or connect to the cluster, once; `jobs` sizes a pool without `size`."""
        with self._lock:
            if self.submit is not None:
                return
            if self.scheduler:
                from distributed import Client, as_completed as dask_completed

                client = Client(self.scheduler)
                self.submit = lambda key, fn, *args: client.submit(
                    fn, *args, key=f"sphstudy-case-{key}", pure=False)
                self.completed, self._close = dask_completed, lambda signum: client.close()
                return
            asked = self.workers or os.cpu_count() or 1
            workers = max(1, min(asked, self.size or jobs))
            # Spawned workers start a fresh interpreter, so numba reads NUMBA_NUM_THREADS
            # at import; workers are spawned as cases are submitted, so it stays set. The
            # threads follow the workers asked for, not the cases left: a case's result
            # is exact for its thread count only (the pair pass sums per thread), and a
            # case rerun alone must give the result it gave among the others.
            previous = (_set_numba_threads("1") if asked > 1
                        else os.environ.get("NUMBA_NUM_THREADS"))
            pool = Pool(workers)

            def close(signum: int | None) -> None:
                try:
                    pool.shutdown(signum)
                finally:
                    _set_numba_threads(previous)

            self.submit = lambda key, fn, *args: pool.submit(fn, *args)
            self.completed, self._close = as_completed, close

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: object) -> None:
        if self._close is not None:
            interrupted = isinstance(exc, KeyboardInterrupt)
            self._close(getattr(exc, "signum", signal.SIGINT) if interrupted else None)


def run_batch(executor: Executor, store: CaseStore, jobs: dict[str, str], *,
              force: bool = False,
              finished: Callable[[str, dict[str, Any], bool], None] | None = None,
              ) -> dict[str, dict[str, Any]]:
    """Run each ``key: spec JSON`` of `jobs` into `store` on `executor`, skipping those
    with a finished result (none with `force`); return every key's result, in `jobs`
    order (a skipped case's is its stored summary). `finished(key, result, ran)` is
    called for each case, the skipped ones first (``ran`` False)."""
    store.create()
    results: dict[str, dict[str, Any]] = {}
    todo: dict[str, str] = {}
    for key, spec_data in jobs.items():
        with executor.reading:
            status = None if force else store.read_status(key)
        if status is None:
            if force:
                store.clear(key)
            todo[key] = spec_data
        else:
            results[key] = status
            if finished:
                finished(key, status, False)

    def ran(key: str, result: dict[str, Any]) -> None:
        results[key] = result
        if finished:
            finished(key, result, True)

    if todo:
        executor.open(len(todo))
        run_cases(executor.submit, executor.completed, store, todo, ran)
    return {key: results[key] for key in jobs}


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
    unique = study.unique()
    firsts = study.unique_cases()
    outcome = StudyOutcome()
    done = 0

    def finished(key: str, result: dict[str, Any], ran: bool) -> None:
        nonlocal done
        done += 1
        outcome.ran += ran
        outcome.skipped += not ran
        if progress:
            progress(done, len(unique), key, result)

    jobs = {key: json.dumps(firsts[key].data) for key in unique}
    with Executor(workers, scheduler) as executor:
        outcome.results = run_batch(executor, store, jobs, force=force, finished=finished)
    for result in outcome.results.values():
        outcome.failed += result["status"] == "failed"
        outcome.unstable += result["status"] == "unstable"
    if collect:
        outcome.dataset = write_study_dataset(study, directory, command=command)
    return outcome
