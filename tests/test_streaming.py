"""Outputs streamed to the result file as they are taken, and restart dumps that stay small
and cannot run code.

Memory does not grow with the number of snapshots, a dump does not grow with the run's
length, a crafted dump (a pickle, or an ``.npz`` holding objects) is refused unread, and a
run killed at a random moment leaves a file that reads whole up to its last sample and
resumes to the uninterrupted result.
"""

from __future__ import annotations

import json
import os
import pickle
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np
import pytest
import xarray as xr

import sphstudy
from sphstudy.runner import partial_path, restart_path
from sphstudy.runner.output import BATCH
from sphstudy.spec.errors import SpecError
from sphstudy.spec.loading import parse_spec
from test_restart import SPHSTUDY, WALL_CLOCK_VARIABLES, _assert_same_result
from tiny_specs import drop, put, tiny_spec, write_spec

TESTS = Path(__file__).parent
REPO = TESTS.parent


# --- memory does not grow with the number of snapshots --------------------------------


def _box_fluid(spacing: float, steps: int, snapshot_interval: float | None) -> dict[str, Any]:
    """The tiny two-block impact as a fluid, without groups or probes, at `spacing`."""
    data = tiny_spec(particles={"spacing": spacing}, control={"max_steps": steps})
    for path in ("materials.strength", "regions.flyer.strength", "regions.target.strength",
                 "groups", "output.probes", "output.restart"):
        drop(data, path)
    if snapshot_interval is None:
        drop(data, "output.snapshots.interval")
    else:
        put(data, "output.snapshots.interval", snapshot_interval)
    return data


_PEAK_RSS = """
import json, resource, sys
import sphstudy
sphstudy.run(sphstudy.parse_spec(json.loads(sys.argv[1])), sys.argv[2]).close()
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def _peak_rss_kib(data: dict[str, Any], out: Path) -> int:
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    done = subprocess.run([sys.executable, "-c", _PEAK_RSS, json.dumps(data), str(out)],
                          capture_output=True, text=True, env=env, cwd=REPO, timeout=600)
    assert done.returncode == 0, done.stderr
    return int(done.stdout.split()[-1])


@pytest.mark.slow
def test_memory_does_not_grow_with_the_number_of_snapshots(tmp_path):
    # 2 x 122 x 122 = 29768 particles; 199 steps: a snapshot every step (interval far below
    # dt) is 200 snapshots, 1.4 MB each; without an interval, the first and the last.
    spacing, steps = 0.5 / 122, 199
    many = _peak_rss_kib(_box_fluid(spacing, steps, 1.0e-15), tmp_path / "many.nc")
    few = _peak_rss_kib(_box_fluid(spacing, steps, None), tmp_path / "few.nc")
    with xr.open_datatree(tmp_path / "many.nc") as tree:
        assert tree["snapshots"].ds.sizes == {"time": 200, "particle": 29768, "axis": 2}
    with xr.open_datatree(tmp_path / "few.nc") as tree:
        assert tree["snapshots"].ds.sizes["time"] == 2
    assert abs(many - few) <= 0.10 * few, \
        f"peak RSS {many / 1024:.0f} MiB with 200 snapshots, {few / 1024:.0f} MiB with 2"


# --- restart dumps do not grow with the run's length ------------------------------------


class _DumpSizes:
    """A progress callback reading every new restart dump of `out`: the bytes of its
    arrays other than the buffered records, and how many history records it buffers."""

    def __init__(self, out: Path):
        self.path = restart_path(out)
        self.seen: tuple[int, int] | None = None
        self.sizes: list[int] = []
        self.buffered: list[int] = []
        self.steps: list[int] = []

    def __call__(self, state: Any, max_time: float) -> None:
        try:
            stat = self.path.stat()
        except FileNotFoundError:
            return
        if (stat.st_ino, stat.st_mtime_ns) != self.seen:
            self.seen = (stat.st_ino, stat.st_mtime_ns)
            with np.load(self.path) as dump:
                self.sizes.append(sum(dump[k].nbytes for k in dump.files if ".pending." not in k))
                self.buffered.append(len(dump["recorders.history.pending.time"])
                                     if "recorders.history.pending.time" in dump.files else 0)
            self.steps.append(state.step)


def test_restart_dump_size_does_not_grow_with_the_run(tmp_path):
    data = json.loads(sphstudy.load_spec(REPO / "studies" / "seed_scene.yaml").to_json())
    put(data, "control.max_steps", 400)  # about 7.5 us, a dump every 0.5 us: 14 dumps
    out = tmp_path / "seed.nc"
    sizes = _DumpSizes(out)
    sphstudy.run(parse_spec(data), out, progress=sizes).close()
    assert len(sizes.sizes) >= 10 and sizes.steps[-1] > 5 * sizes.steps[0]
    assert sizes.sizes[-1] == sizes.sizes[0], \
        f"dump of step {sizes.steps[0]}: {sizes.sizes[0]} B; of step {sizes.steps[-1]}: " \
        f"{sizes.sizes[-1]} B"
    # the history records a dump carries are those not yet written: at most one batch
    assert 0 < max(sizes.buffered) <= BATCH and sizes.buffered[-1] < max(sizes.buffered)
    assert not restart_path(out).exists()


# --- a dump that would run code is refused -------------------------------------------------


class _Touch:
    """Unpickling this creates `path`: code run by loading a file."""

    def __init__(self, path: Path):
        self.path = path

    def __reduce__(self):
        return open, (str(self.path), "w")


def test_a_dump_that_runs_code_when_unpickled_is_refused(tmp_path, spec_file, cli):
    control = tmp_path / "control-marker"
    pickle.loads(pickle.dumps(_Touch(control))).close()  # the crafted pickle does run code
    assert control.exists()

    spec = parse_spec(tiny_spec())
    out = tmp_path / "b.nc"
    marker = tmp_path / "marker"
    payload = {"version": 2, "spec": spec.to_json(), "state": _Touch(marker)}
    restart_path(out).write_bytes(pickle.dumps(payload))
    with pytest.raises(SpecError, match="has an unknown format"):
        sphstudy.run(spec, out, resume=True)
    result = cli("run", spec_file(tiny_spec()), "-o", out, "--resume", "-q")
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert f"restart file {restart_path(out)} has an unknown format" in result.output

    # An .npz of the current layout whose state holds an object array (saved by pickling).
    with open(restart_path(out), "wb") as fh:
        np.savez(fh, version=3, spec=np.array(spec.to_json()),
                 **{"state.x": np.array([_Touch(marker)], dtype=object)})
    with pytest.raises(SpecError, match="has an unknown format"):
        sphstudy.run(spec, out, resume=True)
    assert not marker.exists()
    assert not out.exists() and not partial_path(out).exists()  # refused before anything ran


# --- a run killed at a random moment ---------------------------------------------------------


def _assert_complete(path: Path) -> dict[str, int]:
    """Every record of every group written whole; returns the records per group."""
    counts = {}
    with netCDF4.Dataset(path) as ds:
        groups = [ds["history"], ds["snapshots"], *ds["probes"].groups.values()]
        for group in groups:
            n = len(group.dimensions["time"])
            assert n > 0, group.path
            for var in group.variables.values():
                if "time" not in var.dimensions:
                    continue
                assert var.dimensions[0] == "time" and var.shape[0] == n, (group.path, var.name)
                values = np.ma.getdata(var[:])
                if values.dtype.kind == "f":
                    assert np.isfinite(values).all(), f"{group.path}/{var.name}: unwritten"
                else:
                    fill = netCDF4.default_fillvals[values.dtype.str[1:]]
                    assert (values != fill).all(), f"{group.path}/{var.name}: unwritten"
            assert np.all(np.diff(group["time"][:]) > 0), group.path
            counts[group.path] = n
    return counts


def _assert_prefix(partial: xr.DataTree, whole: xr.DataTree) -> None:
    """The killed run's records are the uninterrupted run's first ones."""
    for node in partial.subtree:
        for name, var in node.ds.variables.items():
            if name in WALL_CLOCK_VARIABLES:
                continue
            other = whole[node.path].ds[name]
            if "time" in var.dims:
                other = other.isel(time=slice(0, partial[node.path].ds.sizes["time"]))
            assert np.array_equal(var.values, other.values), f"{node.path}/{name}"


@pytest.mark.skipif(not SPHSTUDY.exists(), reason="the sphstudy console script is not installed")
def test_run_killed_at_a_random_moment_leaves_a_readable_file_and_resumes(tmp_path):
    # ~2800 steps, history every step, 6 snapshots, a dump every 10 %. (HDF5 has no atomic
    # commit, so a kill inside one of the file's ~30 syncs, each a fraction of a
    # millisecond, could leave its last record unwritten: 0 of 100 such kills did here,
    # 0 of 57 with a snapshot, so a sync, every step.)
    data = tiny_spec(control={"max_time": 5.0e-5},
                     output={"snapshots": {"interval": 1.0e-5}, "restart": {"interval": 5.0e-6}})
    spec_path = write_spec(tmp_path / "spec.yaml", data)
    started = time.perf_counter()
    a = sphstudy.run(parse_spec(data), tmp_path / "a.nc")
    duration = time.perf_counter() - started
    out = tmp_path / "b.nc"
    rng = random.Random()
    for attempt in range(4):  # retried (sooner) only if the run finished before the kill
        delay = rng.uniform(0.0, duration / (attempt + 1))
        proc = subprocess.Popen([str(SPHSTUDY), "run", str(spec_path), "-o", str(out), "-q"],
                                cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 300
        while not restart_path(out).exists() and proc.poll() is None:  # after the first dump
            assert time.monotonic() < deadline, "no restart dump within the timeout"
            time.sleep(0.002)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        finished = out.exists()  # killed on its way out, or not at all
        if proc.returncode == -signal.SIGKILL and not finished:
            break
        for path in (out, partial_path(out), restart_path(out)):
            path.unlink(missing_ok=True)
    else:
        pytest.skip("the run always finished before it could be killed")

    counts = _assert_complete(partial_path(out))
    with xr.open_datatree(partial_path(out)) as partial:
        assert "status" not in partial.attrs
        _assert_prefix(partial, a)
    assert counts["/history"] < a["history"].ds.sizes["time"], f"killed after {delay:.3f} s"

    resumed = subprocess.run([str(SPHSTUDY), "run", str(spec_path), "-o", str(out), "--resume",
                              "-q"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert not restart_path(out).exists()
    _assert_complete(out)
    with xr.open_datatree(out) as b:
        assert b.attrs["status"] == "completed"
        _assert_same_result(a, b)
    a.close()


@pytest.mark.parametrize("change", ["shape", "dtype", "region index", "mass", "buffered name",
                                    "buffered shape", "buffered dtype", "buffered length"])
def test_a_dump_whose_arrays_do_not_fit_the_scene_is_refused(tmp_path, change):
    """A crafted dump with its spec's JSON but arrays the compiled solver would index out of
    bounds (a region index past the material table, a shorter position array), or buffered
    history records the result file's variables cannot take, is refused."""
    spec = parse_spec(tiny_spec())
    out = tmp_path / "b.nc"

    def stop(state, max_time):
        if state.step == 20:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sphstudy.run(spec, out, progress=stop)
    with np.load(restart_path(out), allow_pickle=False) as dump:
        data = {k: dump[k] for k in dump.files}
    if change == "shape":
        data["state.x"] = data["state.x"][:-1]
    elif change == "dtype":
        data["state.mat"] = data["state.mat"].astype(np.float64)
    elif change == "region index":
        data["state.mat"] = np.full_like(data["state.mat"], 1000)
    elif change == "mass":
        data["state.m"] = 2.0 * data["state.m"]
    else:
        key = "recorders.history.pending.total_momentum"
        assert key in data  # the dump buffers history records
        if change == "buffered name":
            data["recorders.history.pending.extra"] = data.pop(key)
        elif change == "buffered shape":
            data[key] = data[key][:, :1]
        elif change == "buffered dtype":
            data[key] = data[key].astype("U8")
        else:
            data[key] = data[key][:-1]
    with open(restart_path(out), "wb") as fh:
        np.savez(fh, **data)
    reason = ("does not hold the particles" if change in ("region index", "mass")
              else "buffered records do not fit" if change.startswith("buffered")
              else "has an unknown format")
    with pytest.raises(SpecError, match=reason):
        sphstudy.run(spec, out, resume=True)
