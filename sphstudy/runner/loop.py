"""The run loop: initialise, step, sample, dump restarts, write the result.

A run ends ``completed`` (reached ``max_time`` or ``max_steps``) or ``unstable`` (a
stability check stopped it: non-finite values, runaway velocity, dt collapse, the EOS
singularity, energy error, clumping; see ``stability.py``), and is classified ``stable``
or ``unstable: <reason>``; either way the result holds everything sampled up to the end. An interrupted run (Ctrl-C)
dumps a restart file instead and writes no result; ``resume=True`` continues it.
"""

import os
import pickle
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from solver import Simulation, State

from ..spec import SpecError
from ..verify import measures as verification
from ..verify.stability import StabilityMonitor
from .output import build_tree, write_atomic
from .recorders import Recorders
from .scene import build_scene

#: Default dt-collapse threshold, as a fraction of the first time step.
MIN_DT_FRACTION = 1.0e-4
RESTART_VERSION = 2


def restart_path(output):
    """Where the restart dumps of a run writing ``output`` go."""
    output = Path(output)
    return output.with_name(output.name + ".restart")


class _Restart:
    """Restart dumps: the solver state, the recorders and the clocks, pickled atomically."""

    def __init__(self, output, interval, spec_json):
        self.path = restart_path(output) if output is not None else None
        self.interval = interval
        self.spec_json = spec_json
        self.next = interval if interval else np.inf

    def due(self, t):
        return self.path is not None and t >= self.next

    def write(self, sim, monitor, recorders, wall):
        payload = {"version": RESTART_VERSION, "spec": self.spec_json,
                   "state": sim.state.to_dict(), "min_dt": sim.num.min_dt,
                   "monitor": monitor, "recorders": recorders, "wall": wall, "next": self.next}
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(payload, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, self.path)

    def advance(self, t):
        if self.interval:
            self.next = (np.floor(t / self.interval + 1e-9) + 1.0) * self.interval

    def load(self):
        with open(self.path, "rb") as fh:
            payload = pickle.load(fh)
        if payload.get("version") != RESTART_VERSION:
            raise SpecError([("", f"restart file {self.path} has an unknown format")])
        if payload["spec"] != self.spec_json:
            raise SpecError([("", f"restart file {self.path} was made by a different spec; "
                              "remove it or run without --resume")])
        self.next = payload["next"]
        return payload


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
            monitor.check(sim, force=at_end())
            recorders.sample(sim, wall, force=sim.status is not None or at_end())
        done = sim.status is not None or at_end()
        if not done and restart.due(s.t):
            restart.advance(s.t)
            restart.write(sim, monitor, recorders, wall)
        if progress is not None:
            progress(s, ctl.max_time)
        if interrupts["pending"]:
            raise KeyboardInterrupt


def run(spec, output=None, *, resume=False, overwrite=False, progress=None, command=None):
    """Run ``spec``; write the result to ``output`` (netCDF4) when given; return the tree.

    ``progress(state, max_time)`` is called after every step. Restart dumps need an
    ``output`` path (they go beside it, see :func:`restart_path`).
    """
    if output is not None and Path(output).exists() and not overwrite:
        raise FileExistsError(f"{output} exists; pass overwrite=True (--overwrite) to replace it")
    scene = build_scene(spec)
    sim = Simulation(scene.state, scene.table, scene.numerics, scene.coupling)
    ctl = spec.control
    restart = _Restart(output, spec.output.restart.interval, spec.to_json())
    wall0 = 0.0
    if resume and restart.path is not None and restart.path.exists():
        payload = restart.load()
        sim.num.min_dt = payload["min_dt"]
        sim.resume(State.from_dict(payload["state"]))
        monitor, recorders = payload["monitor"], payload["recorders"]
        wall0 = payload["wall"]
    else:
        sim.initialise()
        monitor = StabilityMonitor(ctl, sim)
        recorders = Recorders(spec, scene)  # after the first evaluation: it finds the interfaces
        if ctl.min_dt is None:
            sim.num.min_dt = MIN_DT_FRACTION * sim.state.dt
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
    nsteps = s.step
    summary = {
        "status": "completed" if sim.status is None else "unstable",
        "reason": "" if sim.status is None else f"{sim.status} (step {s.step}, t = {s.t:.6g})",
        "steps": nsteps,
        "end_time": s.t,
        "wall_time": wall,
        "particle_steps_per_second": len(s.m) * (nsteps - steps0) / max(wall - wall0, 1e-12),
        "eos_limited": s.eos_limited,
        **monitor.summary(sim),
        "command": command,
    }
    if spec.verification is not None:
        summary.update(verification.errors(spec, scene, s) if summary["status"] == "completed"
                       else dict.fromkeys(verification.MEASURES, np.nan))
    tree = build_tree(spec, scene, recorders, summary)
    if output is not None:
        write_atomic(tree, output)
        if restart.path.exists():
            restart.path.unlink()
    return tree
