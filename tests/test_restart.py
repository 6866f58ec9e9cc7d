"""Restart dumps, resume, refused restarts and unstable runs.

A resumed run must equal the uninterrupted one bit for bit (docs/model.md section 9), whether
it was interrupted in-process (Ctrl-C: the runner dumps and re-raises) or killed outright
(SIGKILL: only the last periodic dump survives). Either way the result file is left
unfinished (no ``status``) and the resumed run continues it.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

import sphstudy
from sphstudy.spec.errors import SpecError
from sphstudy.spec.loading import parse_spec
from sphstudy.runner import partial_path, restart_path
from tiny_specs import tiny_spec, write_spec

#: Differ between an uninterrupted and a resumed run by nature.
WALL_CLOCK_ATTRS = {"wall_time", "particle_steps_per_second", "history"}
WALL_CLOCK_VARIABLES = {"wall_time"}

SPHSTUDY = Path(sys.executable).with_name("sphstudy")


def _assert_same_result(a: xr.DataTree, b: xr.DataTree) -> None:
    """Every variable (coordinates too) of every group equal exactly, wall clock excepted."""
    assert {n.path for n in a.subtree} == {n.path for n in b.subtree}
    checked = 0
    for node in a.subtree:
        other = b[node.path]
        assert set(node.ds.variables) == set(other.ds.variables), node.path
        for name in node.ds.variables:
            if name in WALL_CLOCK_VARIABLES:
                continue
            x, y = node.ds[name].values, other.ds[name].values
            assert x.shape == y.shape, f"{node.path}/{name}"
            assert np.array_equal(x, y), f"{node.path}/{name} differs after resume"
            checked += 1
    assert checked > 20
    for key in set(a.attrs) | set(b.attrs):
        if key not in WALL_CLOCK_ATTRS:
            x, y = a.attrs[key], b.attrs[key]
            nan_ok = isinstance(x, float) or getattr(x, "dtype", None) == float
            assert np.array_equal(x, y, equal_nan=nan_ok), key


class _StopAt:
    """A progress callback that raises KeyboardInterrupt (as Ctrl-C would) after `step`."""

    def __init__(self, step: int):
        self.step = step

    def __call__(self, state: Any, max_time: float) -> None:
        if state.step == self.step:
            raise KeyboardInterrupt


def _names(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


# --- (a) resume equals uninterrupted -----------------------------------------


@pytest.mark.parametrize("stop_step", [1, 123, 200])
def test_resume_after_interrupt_in_process_is_bit_identical(tmp_path, stop_step):
    spec = parse_spec(tiny_spec())  # 2D with strength, ~285 steps, restart every 0.8 us
    a = sphstudy.run(spec, tmp_path / "a.nc")
    assert a.attrs["status"] == "completed" and a.attrs["steps"] > stop_step + 50

    b_path = tmp_path / "b.nc"
    with pytest.raises(KeyboardInterrupt):
        sphstudy.run(spec, b_path, progress=_StopAt(stop_step))
    # An interrupted run leaves its restart dump and an unfinished result beside the final
    # name, nothing under it (and no temporary file).
    assert _names(tmp_path) == ["a.nc", "b.nc.part", "b.nc.restart"]
    assert _dumped_step(restart_path(b_path)) == stop_step
    with xr.open_datatree(partial_path(b_path)) as partial:
        assert "status" not in partial.attrs
        assert partial["history"].ds["step"].values[-1] == stop_step

    b = sphstudy.run(spec, b_path, resume=True)
    assert _names(tmp_path) == ["a.nc", "b.nc"]  # the dump is removed once the result is written
    _assert_same_result(a, b)
    with xr.open_datatree(tmp_path / "a.nc") as fa, xr.open_datatree(b_path) as fb:
        _assert_same_result(fa, fb)


def test_resume_twice_interrupted_is_bit_identical(tmp_path):
    spec = parse_spec(tiny_spec())
    a = sphstudy.run(spec)
    out = tmp_path / "b.nc"
    with pytest.raises(KeyboardInterrupt):
        sphstudy.run(spec, out, progress=_StopAt(60))
    with pytest.raises(KeyboardInterrupt):
        sphstudy.run(spec, out, resume=True, progress=_StopAt(190))
    _assert_same_result(a, sphstudy.run(spec, out, resume=True))


def test_ctrl_c_in_the_middle_of_a_step_still_resumes_bit_identical(tmp_path, monkeypatch):
    from solver.simulation import Simulation

    spec = parse_spec(tiny_spec())
    a = sphstudy.run(spec)
    evaluate = Simulation.evaluate
    fired = []

    def evaluate_then_ctrl_c(self):
        evaluate(self)
        if self.state.step == 99 and not fired:  # inside step 100, between its two kicks
            fired.append(True)
            signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(Simulation, "evaluate", evaluate_then_ctrl_c)
    out = tmp_path / "b.nc"
    with pytest.raises(KeyboardInterrupt):
        sphstudy.run(spec, out)
    assert fired and restart_path(out).exists()
    monkeypatch.setattr(Simulation, "evaluate", evaluate)
    _assert_same_result(a, sphstudy.run(spec, out, resume=True))


def _long_spec() -> dict[str, Any]:
    # ~2800 steps (0.5 s or more) with a dump every 10 %, so a kill lands mid-run.
    return tiny_spec(control={"max_time": 5.0e-5},
                     output={"snapshots": {"interval": 1.0e-5}, "restart": {"interval": 5.0e-6}})


def _dumped_step(path: Path) -> int | None:
    try:
        with np.load(path, allow_pickle=False) as dump:
            return int(dump["state.step"])
    except FileNotFoundError:
        return None


@pytest.mark.skipif(not SPHSTUDY.exists(), reason="the sphstudy console script is not installed")
@pytest.mark.slow
def test_resume_after_sigkill_is_bit_identical(tmp_path):
    data = _long_spec()
    spec_path = write_spec(tmp_path / "spec.yaml", data)
    a = sphstudy.run(parse_spec(data), tmp_path / "a.nc")
    total = a.attrs["steps"]
    out = tmp_path / "b.nc"
    dump = restart_path(out)
    log = tmp_path / "log.txt"

    for attempt in range(3):  # retried only if the run finished before it could be killed
        with open(log, "wb") as fh:
            proc = subprocess.Popen([str(SPHSTUDY), "run", str(spec_path), "-o", str(out), "-q"],
                                    cwd=tmp_path, stdout=fh, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 300
        killed_at = None
        try:
            while proc.poll() is None and time.monotonic() < deadline:
                step = _dumped_step(dump)
                if step is not None and step >= total // 4:  # at least the second dump
                    proc.send_signal(signal.SIGKILL)
                    killed_at = step
                    break
                time.sleep(0.002)
            else:
                if proc.poll() is None:
                    proc.kill()
                    pytest.fail(f"no restart dump within the timeout:\n{log.read_text()}")
        finally:
            proc.wait(timeout=60)
        if killed_at is not None:
            break
        assert proc.returncode == 0, log.read_text()
        out.unlink()  # finished too fast: try again
    else:
        pytest.skip("the run always finished before the restart dump could be seen")

    assert proc.returncode == -signal.SIGKILL
    assert not out.exists()
    with xr.open_datatree(partial_path(out)) as partial:  # unfinished, readable
        assert "status" not in partial.attrs
    dumped = _dumped_step(dump)
    assert dumped is not None and killed_at <= dumped < total  # killed mid-run

    resumed = subprocess.run([str(SPHSTUDY), "run", str(spec_path), "-o", str(out), "--resume", "-q"],
                             cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert "completed" in resumed.stdout
    assert out.exists() and not dump.exists() and not partial_path(out).exists()
    with xr.open_datatree(tmp_path / "a.nc") as fa, xr.open_datatree(out) as fb:
        assert fb.attrs["steps"] == total
        assert "sphstudy run" in fb.attrs["history"] and "--resume" in fb.attrs["history"]
        _assert_same_result(fa, fb)


def test_resume_without_a_dump_starts_from_zero(tmp_path, spec_file, cli):
    path = spec_file(tiny_spec(control={"max_steps": 5}))
    out = tmp_path / "out.nc"
    result = cli("run", path, "-o", out, "--resume", "-q")
    assert result.exit_code == 0, result.output
    assert "no restart dump" in result.output and "starting from t = 0" in result.output
    with xr.open_datatree(out) as tree:
        assert tree.attrs["steps"] == 5
        assert tree["history"].ds["step"].values.tolist() == [0, 1, 2, 3, 4, 5]


# --- (b) a restart made by another spec is refused ----------------------------


def _interrupted_dump(tmp_path: Path) -> Path:
    out = tmp_path / "b.nc"
    with pytest.raises(KeyboardInterrupt):
        sphstudy.run(parse_spec(tiny_spec()), out, progress=_StopAt(40))
    assert restart_path(out).exists()
    return out


@pytest.mark.parametrize("change", [
    {"title": "another title"},
    {"control": {"max_time": 6.0e-6}},
    {"regions": {"flyer": {"velocity": [2.1e4, 0.0]}}},
])
def test_restart_from_another_spec_is_refused(tmp_path, change):
    out = _interrupted_dump(tmp_path)
    before, partial = restart_path(out).read_bytes(), partial_path(out).read_bytes()
    with pytest.raises(SpecError) as info:
        sphstudy.run(parse_spec(tiny_spec(**change)), out, resume=True)
    message = str(info.value)
    assert str(restart_path(out)) in message
    assert "different spec" in message and "without --resume" in message
    assert restart_path(out).read_bytes() == before  # the dump is kept as it was
    assert partial_path(out).read_bytes() == partial  # and so is the unfinished result


def test_cli_refuses_restart_from_another_spec_with_a_message(tmp_path, spec_file, cli):
    out = _interrupted_dump(tmp_path)
    other = spec_file(tiny_spec(title="another title"), "other.yaml")
    result = cli("run", other, "-o", out, "--resume", "-q")
    assert result.exit_code == 1
    assert "Traceback" not in result.output
    assert f"error: {other}: restart file {restart_path(out)} was made by a different spec" \
        in result.output
    assert partial_path(out).exists() and restart_path(out).exists()


# --- (c) an unstable run still writes its result -------------------------------


def _runaway_spec() -> dict[str, Any]:
    # A hot target pushes the flyer's rear faster than its 200 m/s, past max_velocity 210 m/s.
    return tiny_spec(regions={"target": {"energy": 1.0e9}}, control={"max_velocity": 2.1e4})


def test_unstable_run_writes_its_result_and_exits_3(tmp_path, spec_file, cli):
    path = spec_file(_runaway_spec())
    out = tmp_path / "out.nc"
    result = cli("run", path, "-o", out, "-q")
    assert result.exit_code == 3, result.output
    assert "unstable" in result.output and "reason: runaway velocity" in result.output
    assert _names(tmp_path) == ["out.nc", "spec.yaml"]  # no temporary or restart file left
    with xr.open_datatree(out) as tree:
        attrs = tree.attrs
        assert attrs["status"] == "unstable"
        assert "runaway velocity" in attrs["reason"] and "> 21000" in attrs["reason"]
        steps = attrs["steps"]  # the step that failed
        assert 10 < steps < 285  # stopped mid-run, not at the start
        assert f"(step {steps}," in attrs["reason"]
        # Every step is in the history (interval 0), the flagged one too: its state is
        # finite (only a state holding NaN is left out); the snapshots end on it.
        history = tree["history"].ds
        assert history["step"].values.tolist() == list(range(steps + 1))
        assert history["time"].values[-1] == attrs["end_time"] < 5.0e-6
        assert np.isfinite(history["total_energy"].values).all()
        snapshots = tree["snapshots"].ds
        assert snapshots["step"].values[0] == 0 and snapshots["step"].values[-1] == steps
        probe = tree["probes"]["interface"].ds
        assert probe.sizes["time"] == steps + 1


def test_unstable_run_through_the_api(tmp_path):
    tree = sphstudy.run(parse_spec(_runaway_spec()))
    assert tree.attrs["status"] == "unstable"
    assert tree.attrs["reason"].startswith("runaway velocity")


def test_time_step_collapse_is_unstable(tmp_path, spec_file, cli):
    # dt starts at 1.68e-8 and the step's growth is limited, so min_dt 1.7e-8 trips at step 1.
    path = spec_file(tiny_spec(control={"min_dt": 1.7e-8}))
    out = tmp_path / "out.nc"
    result = cli("run", path, "-o", out, "-q")
    assert result.exit_code == 3, result.output
    with xr.open_datatree(out) as tree:
        assert tree.attrs["status"] == "unstable"
        assert tree.attrs["reason"].startswith("time step collapse: dt ")
        assert "< 1.7e-08 (step 1," in tree.attrs["reason"]
        assert tree["history"].ds["step"].values.tolist() == [0, 1]  # finite, so it is kept


def test_a_last_step_clipped_to_max_time_is_not_a_collapse():
    first = sphstudy.run(parse_spec(tiny_spec(control={"max_steps": 100})))
    t100 = float(first["history"].ds["time"].values[-1])
    # The last step is 1e-15 s long: far below 1e-4 of dt, but only because max_time ends it.
    tree = sphstudy.run(parse_spec(tiny_spec(control={"max_time": t100 + 1.0e-15})))
    assert tree.attrs["status"] == "completed", tree.attrs["reason"]
    assert tree.attrs["steps"] == 101
