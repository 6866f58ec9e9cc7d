"""Studies: expansion of axes, refusals, execution (pool, Dask, interruption) and the dataset."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from sphstudy.study.collect import collect_study, open_study, study_path
from sphstudy.spec.errors import SpecError
from sphstudy.study import CaseStore, load_study, parse_study, run_study
from sphstudy.study import executors
from tiny_specs import tiny_spec, write_spec

REPO = Path(__file__).resolve().parents[1]
TIMING = ("wall_time", "particle_steps_per_second", "history_wall_time")
MODES = {"field": "coupling.mode", "values": ["welded", "partial", "disconnected"]}
FACTORS = {"field": "coupling.factor", "values": [0.0, 0.5]}


def base_spec(**overrides):
    """tiny_spec with the blocks pulled apart (coupling matters), short, no snapshots."""
    spec = tiny_spec(regions={"flyer": {"velocity": [-5.0e3, 0.0]}},
                     control={"max_time": 2.0e-6})
    spec["output"]["snapshots"] = {}
    return {**spec, **overrides}


def write_study(directory: Path, axes, base=None, name="study.yaml", **extra) -> Path:
    write_spec(directory / "base.yaml", base or base_spec())
    data = {"title": "test study", "base": "base.yaml", "axes": axes, **extra}
    path = directory / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def timing_free(ds: xr.Dataset) -> xr.Dataset:
    return ds.drop_vars([v for v in TIMING if v in ds])


@pytest.fixture(scope="module")
def main_study(tmp_path_factory):
    """(study file, directory, outcome) of mode x factor over the tiny scene, run once."""
    directory = tmp_path_factory.mktemp("study")
    path = write_study(directory, [MODES, FACTORS])
    out = directory / "out"
    outcome = run_study(load_study(path), out, workers=2)
    return path, out, outcome


# --- expansion -----------------------------------------------------------------


def test_product_expansion_and_dedupe(tmp_path):
    study = load_study(write_study(tmp_path, [MODES, FACTORS]))
    assert [d.name for d in study.dims] == ["mode", "factor"] and study.shape == (3, 2)
    assert len(study.cases) == 6
    # one coupling table, one run: welded at any factor is partial at 0; disconnected
    # at any factor is one run; partial at 0.5 is a third
    assert len(study.unique()) == 3
    key = {(c.values["coupling.mode"], c.values["coupling.factor"]): c.key for c in study.cases}
    assert key["welded", 0.0] == key["welded", 0.5] == key["partial", 0.0]
    assert key["disconnected", 0.0] == key["disconnected", 0.5]
    assert len({key["welded", 0.0], key["disconnected", 0.0], key["partial", 0.5]}) == 3
    study = load_study(write_study(tmp_path, [MODES, {**FACTORS, "values": [1.0]}]))
    key = {c.values["coupling.mode"]: c.key for c in study.cases}
    assert key["partial"] == key["disconnected"] != key["welded"]
    assert all(len(c.key) == 16 and int(c.key, 16) >= 0 for c in study.cases)


def test_welded_at_every_factor_is_one_run(tmp_path):
    axes = [{"field": "coupling.mode", "values": ["welded"]},
            {"field": "coupling.factor", "linspace": {"start": 0, "stop": 1, "num": 4}}]
    study = load_study(write_study(tmp_path, axes))
    assert study.shape == (1, 4) and len(study.unique()) == 1
    assert study.dims[1].values["coupling.factor"] == [0.0, 1 / 3, 2 / 3, 1.0]


def test_zip_expansion(tmp_path):
    axes = [{"field": "regions.flyer.velocity", "values": [[-5e3, 0], [-1e4, 0]], "zip": "impact"},
            {"field": "control.max_time", "values": [1e-6, 2e-6], "zip": "impact"},
            {"field": "coupling.mode", "values": ["welded", "disconnected"]},
            {"field": "smoothing.h_inp", "logspace": {"start": 1.2, "stop": 1.5, "num": 2}}]
    study = load_study(write_study(tmp_path, axes))
    assert [d.name for d in study.dims] == ["impact", "mode", "h_inp"]
    assert study.shape == (2, 2, 2) and len(study.cases) == 8 and len(study.unique()) == 8
    impact = study.dims[0]
    assert impact.coords == {"regions.flyer.velocity": "velocity", "control.max_time": "max_time"}
    first = study.cases[0].spec
    assert first.regions["flyer"].velocity[0] == -5e3 and first.control.max_time == 1e-6
    last = study.cases[-1].spec
    assert last.regions["flyer"].velocity[0] == -1e4 and last.control.max_time == 2e-6
    assert last.smoothing.h_inp == pytest.approx(1.5)


def test_dimension_names_clash_uses_the_full_path(tmp_path):
    axes = [{"field": "regions.flyer.velocity", "values": [[-5e3, 0]]},
            {"field": "regions.target.velocity", "values": [[0, 0], [1e3, 0]]}]
    study = load_study(write_study(tmp_path, axes))
    assert [d.name for d in study.dims] == ["regions_flyer_velocity", "regions_target_velocity"]


def test_disconnect_factor_study_resolves_to_10_runs():
    study = load_study(REPO / "studies" / "disconnect_factor.yaml")
    assert study.shape == (3, 10) and len(study.cases) == 30
    # ten factors of mode partial; welded is partial at 0, disconnected partial at 1
    assert len(study.unique()) == 10
    assert study.cases[0].spec.particles.nparticles == 3000


# --- refusals --------------------------------------------------------------------

BAD = {
    "unknown field": ([{"field": "coupling.fctor", "values": [0.5]}],
                      "axes.0.field", "unknown field 'fctor'"),
    "unknown region": ([{"field": "regions.nope.velocity", "values": [[0, 0]]}],
                       "axes.0.field", "unknown entry 'nope'"),
    "wrong type": ([{"field": "coupling.mode", "values": ["partial"]},
                    {"field": "coupling.factor", "values": [0.5, "abc"]}],
                   "coupling.factor", "case coupling.mode=partial, coupling.factor=abc"),
    "empty axis": ([{"field": "coupling.factor", "values": []}], "axes.0", "empty axis"),
    "unequal zip": ([{"field": "coupling.mode", "values": ["partial", "partial"], "zip": "z"},
                     {"field": "coupling.factor", "values": [0.1, 0.2, 0.3], "zip": "z"}],
                    "axes.0.zip", "equal lengths"),
    "failing case": ([{"field": "coupling.mode", "values": ["welded", "partial"]}],
                     "coupling.factor", "case coupling.mode=partial: mode 'partial' needs a factor"),
}


@pytest.mark.parametrize("name", BAD)
def test_bad_study_is_refused_before_anything_runs(tmp_path, cli, name):
    axes, where, reason = BAD[name]
    path = write_study(tmp_path, axes)
    with pytest.raises(SpecError) as info:
        load_study(path)
    assert any(p == where and reason in r for p, r in info.value.problems), info.value.problems
    out = tmp_path / "out"
    result = cli("study", path, "-o", out)
    assert result.exit_code == 1
    assert f"{path}: {where}: " in result.output and reason in result.output
    assert not out.exists()


def test_inline_base_and_bad_top_level(tmp_path):
    study = parse_study({"base": base_spec(),
                         "axes": [{"field": "coupling.mode", "values": ["welded"]}]})
    assert len(study.cases) == 1
    with pytest.raises(SpecError, match="axes: give axes, cases or both"):
        parse_study({"base": base_spec()}, "s.yaml")
    with pytest.raises(SpecError, match="bogus: Extra inputs"):
        parse_study({"base": base_spec(), "axes": [MODES], "bogus": 1})


# --- execution and the dataset ----------------------------------------------------


def test_study_runs_and_collects(main_study):
    _, out, outcome = main_study
    assert (outcome.ran, outcome.skipped, outcome.failed, outcome.total) == (3, 0, 0, 3)
    ds = open_study(out)
    assert ds.sizes["mode"] == 3 and ds.sizes["factor"] == 2 and ds.sizes["time"] == 201
    assert list(ds["mode"].values) == ["welded", "partial", "disconnected"]
    assert (ds["status"] == "completed").all()
    assert ds["interface_gap"].dims == ("mode", "factor", "time", "group_pair")
    assert ds["probe_interface_pressure"].dims == ("mode", "factor", "time")
    assert ds["final_interface_gap"].dims == ("mode", "factor", "group_pair")
    assert ds["interface_gap"].attrs["units"] == "cm" and "long_name" in ds["interface_gap"].attrs
    assert ds.attrs["Conventions"].startswith("CF") and "linear interpolation" in ds.attrs["resampling"]
    assert json.loads(ds.attrs["study"])["axes"][0]["field"] == "coupling.mode"
    # the final value is the last sample, which the grid's last point reaches exactly
    np.testing.assert_array_equal(ds["final_interface_gap"], ds["interface_gap"].isel(time=-1))


def test_dataset_reads_back_equal(main_study):
    path, out, _ = main_study
    built = collect_study(load_study(path), out)
    with xr.open_dataset(study_path(out)) as back:
        xr.testing.assert_equal(built, back.load())
        assert back["wall_time"].attrs["units"] == "s"


def test_cases_of_one_run_share_its_values_and_coupling_orders_them(main_study):
    _, out, _ = main_study
    ds = timing_free(open_study(out))
    series = [v for v in ds.data_vars if "mode" in ds[v].dims and ds[v].dtype.kind == "f"]
    welded, disconnected = ds.sel(mode="welded", factor=0.0), ds.sel(mode="disconnected", factor=0.0)
    xr.testing.assert_identical(ds.sel(mode="partial", factor=0.0)[series].drop_vars("mode"),
                                welded[series].drop_vars("mode"))
    assert ds["case_key"].sel(mode="partial", factor=0.0) == welded["case_key"]
    # coupling matters in this scene, and the partial weld lies between the two
    gap = ds["final_interface_gap"].isel(group_pair=0)
    assert (gap.sel(mode="welded", factor=0.0) < gap.sel(mode="partial", factor=0.5)
            < gap.sel(mode="disconnected", factor=0.0))
    assert float(abs(welded["interface_gap"] - disconnected["interface_gap"]).max()) > 1e-3


def test_second_run_skips_finished_cases_and_redoes_a_corrupt_one(main_study, tmp_path):
    path, out, _ = main_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    study = load_study(path)
    before = open_study(copy)
    again = run_study(study, copy, workers=2)
    assert (again.ran, again.skipped) == (0, 3)
    victim = CaseStore(copy).result_path(study.cases[0].key)
    victim.write_bytes(b"not a netCDF file")
    redo = run_study(study, copy, workers=2)
    assert (redo.ran, redo.skipped, redo.failed) == (1, 2, 0)
    xr.testing.assert_equal(timing_free(open_study(copy)), timing_free(before))
    forced = run_study(study, copy, workers=2, force=True)
    assert (forced.ran, forced.skipped) == (3, 0)


def test_unstable_and_failing_cases_do_not_stop_the_others(tmp_path):
    axes = [{"field": "control.max_velocity", "values": [1.0e2, 1.0e9]},
            {"field": "regions.target.shape.lower", "values": [[0.0, 0.0], [-0.2, 0.0]]}]
    path = write_study(tmp_path, axes)
    study = load_study(path)
    out = tmp_path / "out"
    outcome = run_study(study, out, workers=2)
    assert (outcome.ran, outcome.failed, outcome.unstable) == (4, 2, 1)
    ds = open_study(out)
    status = ds["status"].values
    assert list(status[:, 0]) == ["unstable", "completed"]
    assert list(status[:, 1]) == ["failed", "failed"]  # the blocks overlap: refused at build
    assert "runaway" in str(ds["reason"].values[0, 0])
    assert "overlap" in str(ds["reason"].values[0, 1])
    assert np.isnan(ds["steps"].values[:, 1]).all() and ds["steps"].values[1, 0] > 0
    failed_key = study.cases[1].key
    store = CaseStore(out)
    assert json.loads(store.failure_path(failed_key).read_text())["status"] == "failed"
    assert store.result_path(study.cases[0].key).is_file()  # the unstable result is kept
    again = run_study(study, out, workers=2)
    assert (again.ran, again.skipped) == (2, 2)  # failures are retried, results kept


@pytest.mark.slow
def test_dask_cluster_gives_the_same_dataset(main_study, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, out, _ = main_study
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None, env={"NUMBA_NUM_THREADS": "1"}) as cluster:
        outcome = run_study(load_study(path), tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert (outcome.ran, outcome.failed) == (3, 0)
    xr.testing.assert_equal(timing_free(open_study(tmp_path / "dask")), timing_free(open_study(out)))


@pytest.mark.slow
def test_killed_study_resumes_without_recomputing(tmp_path):
    axes = [{"field": "coupling.mode", "values": ["partial"]},
            {"field": "coupling.factor", "values": [0.0, 0.25, 0.5, 1.0]}]
    base = base_spec(control={"max_time": 5.0e-6})
    path = write_study(tmp_path, axes, base=base)
    out = tmp_path / "killed"
    command = [sys.executable, "-c", "from sphstudy.cli import app; app()",
               "study", str(path), "-o", str(out), "--workers", "1", "-q"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    first = None
    deadline = time.monotonic() + 120
    try:
        while first is None and time.monotonic() < deadline and proc.poll() is None:
            done = sorted((out / "cases").glob("*.nc")) if (out / "cases").is_dir() else []
            if done:
                first = done[0]
            else:
                time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker process
        proc.wait()
    assert first is not None, "no case finished before the deadline"
    assert not study_path(out).exists() or proc.returncode == -signal.SIGKILL
    kept = sorted((out / "cases").glob("*.nc"))
    stats = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in kept}
    assert len(kept) < 4, "the study finished before it was killed"
    rerun = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert f"ran {4 - len(kept)}, skipped {len(kept)}, failed 0" in rerun.stdout
    for p, stat in stats.items():
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stat
    reference = tmp_path / "reference"
    run_study(load_study(path), reference, workers=1)  # the same threads per case as above
    xr.testing.assert_equal(timing_free(open_study(out)), timing_free(open_study(reference)))


def test_report_writes_table_and_figures(main_study, tmp_path, cli):
    _, out, _ = main_study
    copy = tmp_path / "r"
    shutil.copytree(out, copy)
    result = cli("report", copy)
    assert result.exit_code == 0, result.output
    assert "welded" in result.output and "completed" in result.output
    pngs = {p.name for p in copy.glob("*.png")}
    assert {"metrics_vs_factor.png", "interface_gap_vs_time.png"} <= pngs
    assert cli("report", tmp_path / "nothing").exit_code == 1


def test_running_cases_report_their_progress_and_clean_up(tmp_path):
    from types import SimpleNamespace

    store = CaseStore(tmp_path)
    store.create()
    with store.progress_writer("0123456789abcdef") as report:
        report(SimpleNamespace(t=2.5e-6, step=40), 1.0e-5)
        assert store.running() == {"0123456789abcdef": 0.25}
        report(SimpleNamespace(t=5.0e-6, step=80), 1.0e-5)  # within half a second: not rewritten
        assert store.running() == {"0123456789abcdef": 0.25}
        store.progress_path("feedfacefeedface").write_text("{not json")
        assert set(store.running()) == {"0123456789abcdef"}  # a torn file is skipped
    assert set(store.running()) == set()  # the ended case's file is gone, the torn one skipped


def test_a_finished_study_leaves_no_progress_files(main_study):
    _, out, outcome = main_study
    assert outcome.ran > 0 and (out / "cases").is_dir()
    assert not list(out.rglob("*.progress.json"))


def test_a_dying_worker_and_progress_leave_whole_records(tmp_path, monkeypatch):
    """A worker process that dies is recorded as failed, and every store write is atomic:
    when the rename fails the previous file is left whole, with no temporary beside it."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from types import SimpleNamespace

    store = CaseStore(tmp_path)
    store.create()
    key = "0123456789abcdef"
    results = {}
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        executors.run_cases(lambda key, fn, *args: pool.submit(os._exit, 3), as_completed,
                            store, {key: "{}"}, results.__setitem__)
    assert results[key]["status"] == "failed" and "BrokenProcessPool" in results[key]["reason"]
    record = json.loads(store.failure_path(key).read_text())
    assert record == {"status": "failed", "reason": results[key]["reason"]}
    assert store.outcome(key) == results[key]
    with store.progress_writer(key) as report:
        report(SimpleNamespace(t=1.0, step=1), 4.0)
        before = store.progress_path(key).read_text()

        def refuse(src, dst):
            raise OSError("disk full")

        monkeypatch.setattr(os, "replace", refuse)
        report.last = 0.0
        with pytest.raises(OSError, match="disk full"):
            report(SimpleNamespace(t=2.0, step=2), 4.0)
        with pytest.raises(OSError, match="disk full"):
            store.record_failure(key, "another reason")
        assert store.progress_path(key).read_text() == before
        assert store.running() == {key: 0.25}
    assert json.loads(store.failure_path(key).read_text()) == record
    assert sorted(p.name for p in store.cases.iterdir()) == [f"{key}.failed.json"]


def test_pool_and_dask_run_one_loop(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    loops = []

    def spy(submit, completed, *args):
        loops.append(completed.__module__.split(".")[0])
        return loop(submit, completed, *args)

    loop = executors.run_cases
    monkeypatch.setattr(executors, "run_cases", spy)
    # the blocks overlap: each case fails fast, at build, in its worker
    axes = [{"field": "regions.target.shape.lower", "values": [[-0.2, 0.0], [-0.3, 0.0]]}]
    study = load_study(write_study(tmp_path, axes))
    pool = run_study(study, tmp_path / "pool", workers=2)
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        dask = run_study(study, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert loops == ["concurrent", "distributed"]
    assert pool.results == dask.results and pool.failed == dask.failed == 2
    assert all("overlap" in r["reason"] for r in pool.results.values())
    xr.testing.assert_equal(open_study(tmp_path / "pool"), open_study(tmp_path / "dask"))
