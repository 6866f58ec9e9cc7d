"""The run loop: initialise, step, sample, dump restarts, finish the result file.

A run ends ``completed`` (reached ``max_time`` or ``max_steps``) or ``unstable`` (a
stability check stopped it: non-finite values, runaway velocity, dt collapse, the EOS
singularity, energy error, clumping; see ``stability.py``), and is classified ``stable``
or ``unstable: <reason>``; either way the result holds everything sampled up to the end.
Samples are streamed, as they are taken, to ``OUT.part`` (see :func:`partial_path`),
renamed to ``OUT`` when the run ends: a file under the final name is always a finished
run. An interrupted run (SIGINT, SIGTERM or a nearly full disk: at the end of its step;
killed: at its last periodic dump) leaves ``OUT.part`` without a ``status``, readable up
to its last sample (killed: its last sync; the dump holds the records after it), and a
restart dump; ``resume=True`` continues them. (A write that
fails outright, as on a disk filled by someone else, may leave ``OUT.part`` unreadable.)
"""

import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from solver import Simulation

from .. import signals
from ..io.atomic import WriteError
from ..verify.stability import StabilityMonitor
from .output import ResultFile
from .recorders import Recorders
from .restart import Restart
from .scene import build_scene

#: Default dt-collapse threshold, as a fraction of the first time step.
MIN_DT_FRACTION = 1.0e-4
#: Free disk space a run keeps in reserve (bytes), at least, and how often (seconds of
#: wall time) it is checked; see :class:`DiskWatch`.
MIN_FREE = 32 * 2**20
DISK_CHECK_INTERVAL = 1.0


class DiskLow(Exception):
    """The result's disk has less free space than the run keeps in reserve."""


class DiskWatch:
    """Stops a run, with a restart dump, before its disk fills: HDF5 has no atomic commit,
    so a write that fails for want of space can leave the result file unreadable, and a
    dump that fails leaves none. Free space is checked every `DISK_CHECK_INTERVAL`; the
    reserve is `MIN_FREE` or four restart dumps, whichever is larger."""

    def __init__(self, folder, state):
        self.folder = folder
        dump = sum(np.asarray(v).nbytes for v in state.to_dict().values())
        self.reserve = max(MIN_FREE, 4 * dump)
        self.last = -np.inf

    def check(self):
        now = time.monotonic()
        if now - self.last < DISK_CHECK_INTERVAL:
            return
        self.last = now
        free = shutil.disk_usage(self.folder).free
        if free < self.reserve:
            raise DiskLow(f"the disk is nearly full ({free / 2**20:.1f} MiB free, less than "
                          f"the {self.reserve / 2**20:.0f} MiB a run keeps in reserve)")


def _loop(sim, ctl, monitor, recorders, restart, progress, start, interrupts, disk):
    """Step until done; check, sample, dump restarts and report progress between steps."""
    s = sim.state

    def at_end():
        return s.t >= ctl.max_time or (ctl.max_steps is not None and s.step >= ctl.max_steps)

    while sim.status is None and not at_end():
        sim.step(ctl.max_time)
        wall = time.perf_counter() - start
        if not sim.broken:  # a state holding NaN is not a result: keep the last good one
            # a stopped run is measured once more: its extremes are the final state's
            monitor.check(sim, force=at_end() or sim.status is not None)
            recorders.sample(sim, wall, force=sim.status is not None or at_end())
        done = sim.status is not None or at_end()
        if not done and restart.due(s.t):
            restart.advance(s.t)
            restart.write(sim, monitor, recorders, wall)
        if progress is not None:
            progress(s, ctl.max_time)
        if interrupts["signum"] is not None:  # deferred to here: a dump never holds half a step
            raise signals.Interrupted(interrupts["signum"])
        if disk is not None and not done:
            disk.check()


def _run(spec, path, restart, saved, progress, command):
    """Run ``spec`` into the result file ``path``: a new one, or, from the dump ``saved``,
    the interrupted run's, continued."""
    scene = build_scene(spec)
    sim = Simulation(scene.state, scene.table, scene.numerics, scene.coupling)
    ctl = spec.control
    if saved is None:
        sim.initialise()
        monitor = StabilityMonitor(ctl, sim)
        if ctl.min_dt is None:
            sim.num.min_dt = MIN_DT_FRACTION * sim.state.dt
        path.unlink(missing_ok=True)  # a new inode: an old result may still be open
        results = ResultFile.create(path, spec, scene)
        wall0 = 0.0
    else:
        restart.check_scene(saved.state, scene.state)
        sim.num.min_dt = saved.min_dt
        sim.resume(saved.state)
        monitor = StabilityMonitor(ctl, sim)
        monitor.restore(saved.monitor)
        results = ResultFile.reopen(path, spec)
        wall0 = saved.wall
    try:
        # after the first evaluation: the recorders find the interfaces in it
        recorders = Recorders(spec, scene, results, None if saved is None else saved.recorders)
        if saved is None:
            recorders.sample(sim, 0.0, force=True)
        start = time.perf_counter() - wall0
        steps0 = sim.state.step
        disk = None if restart.path is None else DiskWatch(path.resolve().parent, sim.state)
        try:
            with signals.deferred() as interrupts:
                _loop(sim, ctl, monitor, recorders, restart, progress, start, interrupts, disk)
        except KeyboardInterrupt:
            if restart.path is not None:
                restart.write(sim, monitor, recorders, time.perf_counter() - start)
            raise
        except DiskLow as low:
            restart.write(sim, monitor, recorders, time.perf_counter() - start)
            raise WriteError(path, f"{low}; stopped at step {sim.state.step} with a restart "
                                   "dump") from None
        wall = time.perf_counter() - start
        s = sim.state
        summary = {
            "status": "completed" if sim.status is None else "unstable",
            "reason": "" if sim.status is None else f"{sim.status} (step {s.step}, t = {s.t:.6g})",
            "steps": s.step,
            "end_time": s.t,
            "wall_time": wall,
            "particle_steps_per_second": len(s.m) * (s.step - steps0) / max(wall - wall0, 1e-12),
            "eos_limited": s.eos_limited,
            "warnings": "\n".join(recorders.warnings()),
            **monitor.summary(sim),
        }
        if spec.verification is not None:
            from ..verify import measures as verification  # scipy: only where asked for

            summary.update(verification.errors(spec, scene, s) if summary["status"] == "completed"
                           else dict.fromkeys(verification.MEASURES, np.nan))
        results.finish(summary, command)
        return summary
    finally:
        results.close()  # an unfinished run's file ends at its last sample


def partial_path(output):
    """Where a run writing ``output`` streams its result until it ends."""
    output = Path(output)
    return output.with_name(output.name + ".part")


def run(spec, output=None, *, resume=False, overwrite=False, progress=None, command=None):
    """Run ``spec`` as :func:`run_to_file` does and return the result tree.

    With ``output``, the tree is ``xr.open_datatree(output)``: lazy, holding the file open
    until closed (``with run(...) as tree``). Without, the run streams into a temporary
    file and the tree is loaded into memory; no restart dumps are written.
    """
    import xarray as xr  # for the tree only: a run streams through netCDF4

    if output is None:
        with tempfile.TemporaryDirectory(prefix="sphstudy-") as tmp:
            path = Path(tmp) / "result.nc"
            _run(spec, path, Restart(None, None, None), None, progress, command)
            with xr.open_datatree(path) as tree:
                return tree.load()
    run_to_file(spec, output, resume=resume, overwrite=overwrite, progress=progress,
                command=command)
    return xr.open_datatree(output)


def run_to_file(spec, output, *, resume=False, overwrite=False, progress=None, command=None):
    """Run ``spec``, streaming the result to :func:`partial_path` of ``output``
    (netCDF4), renamed to ``output`` at the end; return the result's summary attributes
    (``status``, ``reason``, ``steps``, ``end_time``, ``wall_time``, ...), so that a
    caller that needs no more loads no xarray (and no dask).

    ``progress(state, max_time)`` is called after every step. An existing ``output`` is
    refused unless ``overwrite`` (it is replaced when the run ends) or ``resume`` finds
    the restart dump (see :func:`restart_path`): the run continues that dump and the
    unfinished file beside it.
    """
    output = Path(output)
    restart = Restart(output, spec.output.restart.interval, spec.to_json())
    saved = restart.load() if resume and restart.path.exists() else None
    if saved is None and output.exists() and not overwrite:
        raise FileExistsError(f"{output} exists; pass overwrite=True (--overwrite) to replace it")
    partial = partial_path(output)
    summary = _run(spec, partial, restart, saved, progress, command)
    try:
        os.replace(partial, output)
    except OSError as exc:
        raise WriteError(output, exc) from exc
    restart.path.unlink(missing_ok=True)
    return summary
