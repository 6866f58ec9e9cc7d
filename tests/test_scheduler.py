"""Batch-scheduler survival: SIGTERM to a run, to a study and to one of its workers, a
worker killed outright, and the pool that keeps the other cases going.

A run stopped by SIGTERM finishes its step, dumps and exits 143; whatever was stopped, the
resumed results equal, bit for bit, those of runs that were never interrupted, and no
finished case is computed twice.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import sphstudy
from sphstudy.runner import partial_path, restart_path
from sphstudy.spec.loading import parse_spec
from sphstudy.study import CaseStore, load_study, run_study
from sphstudy.study.collect import open_study
from sphstudy.study.pool import Pool, WorkerDied
from test_restart import _assert_same_result
from test_study import timing_free, write_study
from tiny_specs import tiny_spec, write_spec

CLI = [sys.executable, "-c", "from sphstudy.cli import app; app()"]
TERMINATED = 128 + signal.SIGTERM


def _long_spec(**overrides):
    """About 2800 steps (a second or two here), a dump every 10 %: a signal lands mid-run."""
    return tiny_spec(control={"max_time": 5.0e-5},
                     output={"snapshots": {"interval": 1.0e-5}, "restart": {"interval": 5.0e-6}},
                     **overrides)


def _dumped_step(path: Path) -> int | None:
    try:
        with np.load(path, allow_pickle=False) as dump:
            return int(dump["state.step"])
    except (FileNotFoundError, ValueError, OSError, KeyError):
        return None  # absent, or being replaced


def _wait_for(condition, what: str, proc: subprocess.Popen, timeout: float = 300.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"the process ended ({proc.returncode}) before {what}:\n"
                        f"{proc.stdout.read() if proc.stdout else ''}")
        assert time.monotonic() < deadline, f"no {what} within {timeout} s"
        time.sleep(0.005)


def _pool_workers(pid: int) -> list[int]:
    """The spawned pool workers of process `pid` (its children but the resource tracker)."""
    workers = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and b"spawn_main" in cmdline:
            workers.append(int(stat.parent.name))
    return sorted(workers)


# --- one run ---------------------------------------------------------------------------------


def test_sigterm_stops_a_run_at_a_step_with_a_dump_and_resume_is_bit_identical(tmp_path):
    data = _long_spec()
    spec_path = write_spec(tmp_path / "spec.yaml", data)
    a = sphstudy.run(parse_spec(data), tmp_path / "a.nc")
    out = tmp_path / "b.nc"
    proc = subprocess.Popen([*CLI, "run", str(spec_path), "-o", str(out), "-q"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    _wait_for(lambda: _dumped_step(restart_path(out)) is not None, "first restart dump", proc)
    first = _dumped_step(restart_path(out))
    proc.send_signal(signal.SIGTERM)
    output, _ = proc.communicate(timeout=120)
    assert proc.returncode == TERMINATED, output
    assert "terminated (SIGTERM); resume with --resume" in output and "Traceback" not in output
    assert not out.exists()  # nothing under the final name
    with xr.open_datatree(partial_path(out)) as partial:
        stopped = int(partial["history"].ds["step"].values[-1])
    # the dump is the step it stopped at, not the last periodic one
    assert _dumped_step(restart_path(out)) == stopped > first
    assert stopped < a.attrs["steps"]

    resumed = subprocess.run([*CLI, "run", str(spec_path), "-o", str(out), "--resume", "-q"],
                             cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert not restart_path(out).exists() and not partial_path(out).exists()
    with xr.open_datatree(out) as b:
        _assert_same_result(a, b)
    a.close()


# --- studies ---------------------------------------------------------------------------------


FACTORS = [0.0, 0.25, 0.5, 0.75]


@pytest.fixture(scope="module")
def long_study(tmp_path_factory):
    """(study file, the dataset of its uninterrupted run) over four factors of _long_spec."""
    directory = tmp_path_factory.mktemp("long_study")
    axes = [{"field": "coupling.mode", "values": ["partial"]},
            {"field": "coupling.factor", "values": FACTORS}]
    path = write_study(directory, axes, base=_long_spec(
        regions={"flyer": {"velocity": [-5.0e3, 0.0]}}))
    run_study(load_study(path), directory / "reference", workers=2)
    with open_study(directory / "reference") as ds:
        return path, timing_free(ds).load()


def _start_study(path: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "study", str(path), "-o", str(out), "--workers", "2", "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _finished(out: Path) -> dict[Path, tuple[int, int]]:
    return {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "cases").glob("*.nc")}


def _rerun_and_compare(path: Path, out: Path, reference: xr.Dataset,
                       kept: dict[Path, tuple[int, int]]) -> None:
    """Rerun the study: only the unfinished cases run, and the dataset equals the reference."""
    rerun = subprocess.run([*CLI, "study", str(path), "-o", str(out), "--workers", "2", "-q"],
                           capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"ran {len(FACTORS) - len(kept)}, skipped {len(kept)}, failed 0" in rerun.stdout
    for p, stat in kept.items():  # no finished case recomputed
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stat
    with open_study(out) as ds:
        xr.testing.assert_equal(timing_free(ds), reference)
    leftovers = [p.name for p in (out / "cases").iterdir() if not p.name.endswith(".nc")]
    assert leftovers == [], "a finished study leaves its results only"


@pytest.mark.slow
@pytest.mark.parametrize("target", ["parent", "worker"])
def test_sigterm_to_a_study_or_one_worker_dumps_and_the_next_study_resumes(
        long_study, tmp_path, target):
    path, reference = long_study
    out = tmp_path / "study"
    proc = _start_study(path, out)
    store = CaseStore(out)
    _wait_for(lambda: out.joinpath("cases").is_dir() and any(
        _dumped_step(store.restart_path(key)) for key in
        [p.name.split(".")[0] for p in store.cases.glob("*.progress.json")]),
        "a running case with a restart dump", proc)
    workers = _pool_workers(proc.pid)
    assert len(workers) == 2
    os.kill(proc.pid if target == "parent" else workers[0], signal.SIGTERM)
    output, _ = proc.communicate(timeout=180)
    assert proc.returncode == TERMINATED, output
    assert "terminated (SIGTERM)" in output and "Traceback" not in output
    dumps = sorted(store.cases.glob("*.nc.restart"))
    assert dumps, "a stopped case keeps its restart dump"
    assert not list(store.cases.glob("*.failed.json")), "a stopped case is not a failed one"
    assert not list(store.cases.glob("*.progress.json"))
    kept = _finished(out)
    assert len(kept) < len(FACTORS)
    _rerun_and_compare(path, out, reference, kept)


@pytest.mark.slow
def test_a_worker_killed_mid_study_costs_only_its_case_which_resumes(long_study, tmp_path):
    path, reference = long_study
    out = tmp_path / "study"
    proc = _start_study(path, out)
    store = CaseStore(out)
    _wait_for(lambda: out.joinpath("cases").is_dir() and any(
        _dumped_step(d) for d in store.cases.glob("*.nc.restart")), "a restart dump", proc)
    victim = _pool_workers(proc.pid)[0]
    os.kill(victim, signal.SIGKILL)
    output, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, output
    assert f"ran {len(FACTORS)}, skipped 0, failed 0" in output
    with open_study(out) as ds:
        xr.testing.assert_equal(timing_free(ds), reference)
    leftovers = [p.name for p in (out / "cases").iterdir() if not p.name.endswith(".nc")]
    assert leftovers == []


# --- the pool --------------------------------------------------------------------------------


def _die_the_first_time(marker: str, value: int) -> int:
    """Kill this worker the first time it is called for `marker`; then return `value`."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return value


def _square(x: int) -> int:
    return x * x


def test_a_dying_worker_costs_only_its_task_and_is_retried_once(tmp_path):
    pool = Pool(2)
    try:
        twice = pool.submit(os._exit, 3)  # dies on every attempt
        once = pool.submit(_die_the_first_time, str(tmp_path / "marker"), 7)
        others = [pool.submit(_square, x) for x in range(6)]
        assert [f.result(timeout=120) for f in others] == [x * x for x in range(6)]
        assert once.result(timeout=120) == 7  # its retry, on a fresh worker
        with pytest.raises(WorkerDied, match=r"exited with code 3 \(2 attempts\)") as info:
            twice.result(timeout=120)
        assert info.value.exitcode == 3
        assert pool.submit(_square, 9).result(timeout=60) == 81  # the pool goes on
    finally:
        pool.shutdown()


def test_a_task_that_raises_keeps_its_worker():
    pool = Pool(1)
    try:
        with pytest.raises(ZeroDivisionError):
            pool.submit(divmod, 1, 0).result(timeout=60)
        assert pool.submit(_square, 3).result(timeout=60) == 9
    finally:
        pool.shutdown()


def test_a_killed_case_is_recorded_with_its_signal_and_the_study_exits_4(tmp_path, cli,
                                                                          monkeypatch):
    """A case whose worker dies on both attempts is `failed`, naming the signal; the study
    records the others, collects its dataset and exits 4."""
    from sphstudy.study import executors

    path = write_study(tmp_path, [{"field": "coupling.mode", "values": ["partial"]},
                                  {"field": "coupling.factor", "values": [0.0, 0.5]}],
                       base=tiny_spec(control={"max_steps": 5}))
    monkeypatch.setattr(executors, "run_case", _KillAtHalf())
    result = cli("study", path, "-o", tmp_path / "out", "--workers", "2", "-q")
    assert result.exit_code == 4, result.output
    assert "ran 2, skipped 0, failed 1" in result.output
    assert "killed by signal 9 (SIGKILL) (2 attempts)" in result.output
    with open_study(tmp_path / "out") as ds:
        status = ds["status"].values.ravel().tolist()
    assert sorted(status) == ["completed", "failed"]


class _KillAtHalf:
    """A picklable stand-in for run_case that kills its worker for the factor-0.5 case."""

    def __call__(self, spec_data, directory, key):
        from sphstudy.study.executors import run_case

        if '"factor": 0.5' in spec_data:
            os.kill(os.getpid(), signal.SIGKILL)
        return run_case(spec_data, directory, key)


@pytest.mark.slow
def test_a_dask_worker_killed_mid_case_costs_nothing_but_time(long_study, tmp_path):
    """On Dask, worker loss is Dask's own business: the nanny restarts the worker, the
    scheduler reschedules its task, and the case resumes from its restart dump."""
    distributed = pytest.importorskip("distributed")
    import threading

    path, reference = long_study
    out = tmp_path / "dask"
    store = CaseStore(out)
    killed = []

    def kill_one_worker(pid):
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not killed:
            if store.cases.is_dir() and any(_dumped_step(d) for d in
                                            store.cases.glob("*.nc.restart")):
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.01)

    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None,
                                  env={"NUMBA_NUM_THREADS": "1"}) as cluster:
        with distributed.Client(cluster) as client:
            pid = next(iter(client.run(os.getpid).values()))
        watcher = threading.Thread(target=kill_one_worker, args=(pid,), daemon=True)
        watcher.start()
        outcome = run_study(load_study(path), out, scheduler=cluster.scheduler_address)
        watcher.join()
    assert killed, "no restart dump appeared before the study ended"
    assert outcome.failed == 0 and outcome.ran == len(FACTORS)
    with open_study(out) as ds:
        xr.testing.assert_equal(timing_free(ds), reference)
