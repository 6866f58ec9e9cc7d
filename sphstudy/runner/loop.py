"""The run loop: initialise, step, sample, dump restarts, finish the result file.

A run ends ``completed`` (reached ``max_time`` or ``max_steps``) or ``unstable`` (a
stability check stopped it: non-finite values, runaway velocity, dt collapse, the EOS
singularity, energy error, clumping; see ``stability.py``), and is classified ``stable``
or ``unstable: <reason>``; either way the result holds everything sampled up to the end.
Samples are written to the result file as they are taken, so an interrupted run (Ctrl-C,
or killed) leaves a file without a ``status`` up to its last sample, and a restart dump
(Ctrl-C: at the step it stopped; killed: the last periodic one); ``resume=True``
continues it.
"""

import signal
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import xarray as xr

from solver import Simulation

from ..verify import measures as verification
from ..verify.stability import StabilityMonitor
from .output import ResultFile
from .recorders import Recorders
from .restart import Restart
from .scene import build_scene

#: Default dt-collapse threshold, as a fraction of the first time step.
MIN_DT_FRACTION = 1.0e-4


@contextmanager
def _interrupts_between_steps():
    """Defer Ctrl-C to the end of the step, so a restart dump never holds half a step."""
    flag = {"pending": False}
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        flag["pending"] = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def _loop(sim, ctl, monitor, recorders, restart, progress, start, interrupts):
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
        if interrupts["pending"]:
            raise KeyboardInterrupt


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
        try:
            with _interrupts_between_steps() as interrupts:
                _loop(sim, ctl, monitor, recorders, restart, progress, start, interrupts)
        except KeyboardInterrupt:
            if restart.path is not None:
                restart.write(sim, monitor, recorders, time.perf_counter() - start)
            raise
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
            **monitor.summary(sim),
        }
        if spec.verification is not None:
            summary.update(verification.errors(spec, scene, s) if summary["status"] == "completed"
                           else dict.fromkeys(verification.MEASURES, np.nan))
        results.finish(summary, command)
    finally:
        results.close()  # an unfinished run's file ends at its last sample


def run(spec, output=None, *, resume=False, overwrite=False, progress=None, command=None):
    """Run ``spec``, streaming the result to ``output`` (netCDF4); return the result tree.

    With ``output``, the tree is ``xr.open_datatree(output)``: lazy, holding the file open
    until closed (``with run(...) as tree``). Without, the run streams into a temporary
    file and the tree is loaded into memory; no restart dumps are written.
    ``progress(state, max_time)`` is called after every step. An existing ``output`` is
    refused unless ``overwrite`` (then removed) or ``resume`` finds its restart dump (see
    :func:`restart_path`): the run continues that dump and that file.
    """
    if output is None:
        with tempfile.TemporaryDirectory(prefix="sphstudy-") as tmp:
            path = Path(tmp) / "result.nc"
            _run(spec, path, Restart(None, None, None), None, progress, command)
            with xr.open_datatree(path) as tree:
                return tree.load()
    output = Path(output)
    restart = Restart(output, spec.output.restart.interval, spec.to_json())
    saved = restart.load() if resume and restart.path.exists() else None
    if saved is None and output.exists() and not overwrite:
        raise FileExistsError(f"{output} exists; pass overwrite=True (--overwrite) to replace it")
    _run(spec, output, restart, saved, progress, command)
    restart.path.unlink(missing_ok=True)
    return xr.open_datatree(output)
