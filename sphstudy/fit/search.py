"""The search: a grid batch, then scipy.optimize per fit, every evaluation a case of the
fit's store (docs/choices.md, "Fits").

The reference runs and the grid run as one batch (the grid is the same for every fit).
Each fit then refines in its own thread, from its best grid point: one parameter by
``minimize_scalar(method="bounded")`` between that point's grid neighbours, two by
Nelder-Mead within the bounds from a simplex of half grid steps. Its objective sends
the evaluation to the shared executor and waits, so the workers stay busy with every
fit at once. The optimisers see only misfits read from case files, which do not depend
on when or where a case ran, so neither do the results; a point asked for twice (by
two fits, or twice by one) runs once.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from ..spec import SpecError
from ..study.executors import Executor, run_batch
from ..study.store import CaseStore
from .load import Fit
from .objective import Comparison, Misfit
from .selection import Series, read_series

__all__ = ["PENALTY", "Evaluation", "FitResult", "Runs", "grid_points", "refine_all", "to_values"]

#: A failed evaluation's objective, as the optimiser sees it: this times the worst
#: usable grid value of that fit.
PENALTY = 10.0
_USABLE = ("completed", "unstable")

Progress = Callable[[str], None]


class Stopped(Exception):
    """Raised in a fit's thread once another has failed or the run was interrupted."""


@dataclass
class Evaluation:
    """One model point: its parameter values, case key and how its run ended."""

    values: tuple[float, ...]
    key: str | None
    status: str
    reason: str = ""
    grid: bool = False


@dataclass
class FitResult:
    """One fit's optimum (an evaluated point), how the optimiser ended, and the final
    bracket per parameter."""

    optimum: tuple[float, ...] | None
    message: str
    converged: bool
    requested: int
    bracket: list[tuple[float, float]] = field(default_factory=list)


class Runs:
    """The cases of one fit session: each point's case run once through the shared
    executor, whichever thread asks, and each result's series read once."""

    def __init__(self, fit: Fit, store: CaseStore, executor: Executor):
        self.fit, self.store, self.executor = fit, store, executor
        self.lock = threading.Lock()
        self.results: dict[str, dict[str, Any]] = {}
        self.running: dict[str, threading.Event] = {}
        self.evaluations: dict[tuple[float, ...], Evaluation] = {}
        self.specs: dict[str, str] = {}
        self.series: dict[str, tuple[Series, str] | str] = {}
        self.ran = self.reused = 0

    def _finished(self, key: str, result: dict[str, Any], ran: bool) -> None:
        with self.lock:
            self.ran += ran
            self.reused += not ran

    def run(self, jobs: dict[str, str]) -> None:
        """Run the cases of `jobs` (key: spec JSON) not yet run in this session; wait for
        those another thread is running."""
        mine: dict[str, str] = {}
        waits = []
        with self.lock:
            for key, data in jobs.items():
                if key in self.results:
                    continue
                if key in self.running:
                    waits.append(self.running[key])
                else:
                    self.running[key] = threading.Event()
                    mine[key] = data
        try:
            if mine:
                results = run_batch(self.executor, self.store, mine, finished=self._finished)
                with self.lock:
                    self.results.update(results)
        finally:
            with self.lock:
                for key in mine:
                    self.running.pop(key).set()
        for event in waits:
            event.wait()
        if any(key not in self.results for key in jobs):
            raise Stopped("a case was interrupted")

    def evaluate(self, points: list[tuple[float, ...]], grid: bool = False,
                 extra: dict[str, str] | None = None) -> list[Evaluation]:
        """The evaluations at `points` (parameter values), running what is missing, in
        one batch with the cases of `extra` (key: spec JSON)."""
        found = []
        for values in points:
            ev = self.evaluations.get(values)
            if ev is None:
                try:
                    key, data = self.fit.model(values)
                    ev = Evaluation(values, key, "pending", "", grid)
                except SpecError as exc:
                    key, data = None, None
                    ev = Evaluation(values, None, "invalid", str(exc), grid)
                with self.lock:
                    if key is not None:
                        self.specs.setdefault(key, data)
                    ev = self.evaluations.setdefault(values, ev)
            found.append(ev)
        self.run({**(extra or {}), **{ev.key: self.specs[ev.key] for ev in found if ev.key}})
        with self.lock:
            for ev in found:
                if ev.status == "pending":
                    result = self.results[ev.key]
                    ev.status, ev.reason = result["status"], str(result.get("reason") or "")
        return found

    def read(self, key: str) -> tuple[Series, str] | str:
        """The objective's series of case `key` and its units, or why there is none."""
        if key not in self.series:
            result = self.results[key]
            if result["status"] not in _USABLE:
                found: tuple[Series, str] | str = (f"the run {result['status']}: "
                                                   f"{result.get('reason', '')}")
            else:
                try:
                    with self.executor.reading:
                        found = read_series(self.store.result_path(key), self.fit.objective)
                except (OSError, ValueError) as exc:
                    found = str(exc)
            with self.lock:
                self.series.setdefault(key, found)
        return self.series[key]

    def misfit(self, comparison: Comparison, ev: Evaluation) -> Misfit | None:
        """The misfit of evaluation `ev`, None when its run gives no usable series."""
        if ev.key is None or ev.status not in _USABLE:
            return None
        found = self.read(ev.key)
        return comparison.misfit(found[0]) if isinstance(found, tuple) else None


def grid_points(fit: Fit) -> list[tuple[float, ...]]:
    """The first batch's points in u (fractions of the bounds), in grid order."""
    axes = [[k / (n - 1) for k in range(n)] for n in fit.grid]
    return [tuple(p) for p in itertools.product(*axes)]


def to_values(fit: Fit, u: tuple[float, ...]) -> tuple[float, ...]:
    """The parameter values at `u`."""
    return tuple(p.value(x) for p, x in zip(fit.parameters, u))


def _refine(fit: Fit, runs: Runs, comparison: Comparison, label: str, stop: threading.Event,
            progress: Progress) -> FitResult:
    """One fit: from its best grid point to the optimum (see the module docstring)."""
    grid = grid_points(fit)
    misfits = [runs.misfit(comparison, ev)
               for ev in runs.evaluate([to_values(fit, u) for u in grid])]
    values = np.array([m.value if m else np.inf for m in misfits])
    if not np.isfinite(values).any():
        return FitResult(None, "no grid point gave a usable run", False, len(grid))
    best = int(np.argmin(values))
    penalty = PENALTY * max(float(values[np.isfinite(values)].max()), 1e-300)
    asked: dict[tuple[float, ...], float] = dict(zip(grid, values))
    budget = fit.spec.search.max_evaluations - len(grid)
    tol = fit.spec.search.tolerance

    def objective(u: Any) -> float:
        key = tuple(float(x) for x in np.atleast_1d(u))
        if key not in asked:
            if stop.is_set():
                raise Stopped("stopped")
            ev = runs.evaluate([to_values(fit, key)])[0]
            m = runs.misfit(comparison, ev)
            asked[key] = m.value if m else penalty
            shown = ", ".join(f"{p.field}={v:.6g}" for p, v in zip(fit.parameters, ev.values))
            progress(f"{label}{shown}: {'objective %.4g' % m.value if m else ev.status}")
        return asked[key]

    if len(fit.parameters) == 1:
        n = fit.grid[0]
        lo, hi = grid[max(best - 1, 0)][0], grid[min(best + 1, n - 1)][0]
        res = minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                              options={"xatol": tol, "maxiter": budget})
        x = (float(res.x),)
    else:
        x0 = np.array(grid[best])
        steps = np.array([1.0 / (n - 1) for n in fit.grid]) / 2
        simplex = [x0] + [x0 + np.where(np.arange(len(x0)) == k,
                                        steps * (1 if x0[k] + steps[k] <= 1 else -1), 0.0)
                          for k in range(len(x0))]
        res = minimize(objective, x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(x0),
                       options={"xatol": tol, "fatol": np.inf, "maxfev": budget,
                                "initial_simplex": np.array(simplex)})
        x = tuple(float(v) for v in res.x)
        vertices = res.final_simplex[0]
        bracket = [(float(vertices[:, k].min()), float(vertices[:, k].max()))
                   for k in range(len(x))]
    optimum = min((x, grid[best]), key=lambda u: objective(u))  # the grid point if better
    if len(fit.parameters) == 1:  # the nearest evaluations on either side
        bracket = [(max((u[0] for u in asked if u[0] < optimum[0]), default=optimum[0]),
                    min((u[0] for u in asked if u[0] > optimum[0]), default=optimum[0]))]
    return FitResult(to_values(fit, optimum), str(res.message), bool(res.success), len(asked),
                     [(p.value(a), p.value(b)) for p, (a, b) in zip(fit.parameters, bracket)])


def refine_all(fit: Fit, runs: Runs, comparisons: list[Comparison], progress: Progress
               ) -> list[FitResult]:
    """Every fit, each in its own thread; a failure in one stops the others."""
    stop = threading.Event()
    labels = [", ".join(f"{f}={v}" for f, v in point.values.items()) for point in fit.points]

    def one(j: int) -> FitResult:
        try:
            return _refine(fit, runs, comparisons[j], f"[{labels[j]}] " if labels[j] else "",
                           stop, progress)
        except BaseException:
            stop.set()
            raise

    with ThreadPoolExecutor(max_workers=len(fit.points)) as threads:
        futures = [threads.submit(one, j) for j in range(len(fit.points))]
        try:
            wait(futures)
        except BaseException:
            stop.set()
            raise
    errors = [f.exception() for f in futures if f.exception() is not None]
    if errors:  # the failure itself, not the fits it stopped
        raise next((e for e in errors if not isinstance(e, Stopped)), errors[0])
    return [f.result() for f in futures]
