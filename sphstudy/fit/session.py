"""Running a checked fit into a directory: the case store, the search, and what is
measured at each optimum; then ``fit.nc`` and the report.

``DIR/cases/<key>.nc`` are the model and reference runs (the study case store), so a
rerun, or a second fit sharing the directory, reuses every finished run, and a killed
fit loses only its unfinished ones.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..spec import SpecError
from ..study.executors import Executor
from ..study.store import CaseStore
from .dataset import open_fit, write_fit_dataset
from .load import Fit, ReferencePoint
from .objective import Comparison, uncertainty
from .quantities import UnitsError, conversion_factor
from .report import write_report
from .search import Evaluation, FitResult, Runs, grid_points, refine_all, to_values
from .selection import Series, quantity, read_series
from .spec import Measure

__all__ = ["FitOutcome", "run_fit"]


@dataclass
class FitOutcome:
    """Everything a fit found, per evaluation and per reference point (fit)."""

    fit: Fit
    directory: Path
    evaluations: list[Evaluation]  # by parameter values
    results: list[FitResult]  # per reference point
    objective: np.ndarray  # (points, evaluations), NaN where unusable
    mean_square: np.ndarray  # (points, evaluations)
    samples: np.ndarray  # (points,): reference samples compared
    uncertainty: np.ndarray  # (points, parameters)
    references: list[Series]  # per point, in the model's units
    best: list[np.ndarray]  # per point: the best fit on the reference's times
    measures: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    ran: int = 0
    reused: int = 0
    dataset: Path | None = None
    report: list[Path] = field(default_factory=list)

    def optimum_index(self, j: int) -> int | None:
        """Index in `evaluations` of fit `j`'s optimum."""
        optimum = self.results[j].optimum
        return next((i for i, ev in enumerate(self.evaluations) if ev.values == optimum), None)


def _converted(series: Series, units: str, system: str, sel) -> Series:
    return Series(series.t, series.y * conversion_factor(units, system, quantity(sel)))


def _reference(fit: Fit, runs: Runs, point: ReferencePoint) -> Series:
    if point.series is not None:
        return point.series
    found = runs.read(point.key)
    if isinstance(found, str):
        where = ", ".join(f"{f}={v}" for f, v in point.values.items())
        raise SpecError([("reference.run", f"the reference run{' at ' + where if where else ''} "
                                           f"(case {point.key}) gives no series: {found}")],
                        fit.source)
    return _converted(*found, fit.base_spec.units, fit.objective)


def _statistic(series: Series, statistic: str) -> float:
    if statistic == "final":
        return float(series.y[-1])
    if statistic in ("max", "min"):
        return float(getattr(np, statistic)(series.y))
    if len(series.t) < 2:
        return float(series.y[0])
    area = np.sum(0.5 * (series.y[1:] + series.y[:-1]) * np.diff(series.t))
    return float(area / (series.t[-1] - series.t[0]))


def _measure(store: CaseStore, key: str | None, m: Measure, system: str) -> float:
    """Measure `m` of case `key` in the unit system `system`; NaN without a usable run."""
    if key is None or store.read_status(key) is None:
        return np.nan
    try:
        series, units = read_series(store.result_path(key), m)
        return _statistic(_converted(series, units, system, m), m.statistic)
    except (OSError, ValueError, UnitsError, IndexError):
        return np.nan


def _best_of_all(result: FitResult, evaluations: list[Evaluation], objective: np.ndarray,
                 k: int | None) -> None:
    """Make `result`'s optimum the best of every evaluation of the session, when one that
    another fit asked for beats the optimiser's (the fits share their runs, and Brent
    stops at its tolerance), and a one-parameter bracket the nearest evaluations on
    either side, whichever fit asked for them. The set of evaluations depends only on
    misfits, so this is deterministic too."""
    if k is None or not np.isfinite(objective).any():
        return
    best = int(np.nanargmin(objective))
    if objective[best] < objective[k]:
        result.optimum = evaluations[best].values
    if len(result.optimum) == 1:
        x = result.optimum[0]
        others = [ev.values[0] for ev in evaluations]
        result.bracket = [(max((v for v in others if v < x), default=x),
                           min((v for v in others if v > x), default=x))]


def _summary(fit: Fit, runs: Runs, comparisons: list[Comparison], results: list[FitResult],
             series: list[Series], directory: Path) -> FitOutcome:
    """Every evaluation's misfit to every reference, and at each optimum the uncertainty,
    the series on the reference's times and the measures."""
    evaluations = sorted(runs.evaluations.values(), key=lambda ev: ev.values)
    shape = (len(fit.points), len(evaluations))
    outcome = FitOutcome(
        fit, directory, evaluations, results, objective=np.full(shape, np.nan),
        mean_square=np.full(shape, np.nan), samples=np.array([len(c.t) for c in comparisons]),
        uncertainty=np.full((len(fit.points), len(fit.parameters)), np.nan), references=series,
        best=[np.full(len(s.t), np.nan) for s in series], ran=runs.ran, reused=runs.reused)
    for j, comparison in enumerate(comparisons):
        for i, ev in enumerate(evaluations):
            m = runs.misfit(comparison, ev)
            if m is not None:
                outcome.objective[j, i], outcome.mean_square[j, i] = m.value, m.mean_square
    for j, result in enumerate(results):
        _best_of_all(result, evaluations, outcome.objective[j], outcome.optimum_index(j))
    u = np.array([[(v - p.lo) / p.width for p, v in zip(fit.parameters, ev.values)]
                  for ev in evaluations])
    steps = np.array([1.0 / (n - 1) for n in fit.grid])
    widths = np.array([p.width for p in fit.parameters])
    best = [outcome.optimum_index(j) for j in range(len(fit.points))]
    for j, (s, k) in enumerate(zip(series, best)):
        if k is None:
            continue
        outcome.uncertainty[j] = widths * uncertainty(u, outcome.mean_square[j], k, steps,
                                                      int(outcome.samples[j]))
        found = runs.read(evaluations[k].key)
        if isinstance(found, tuple):
            model = found[0]
            covered = (s.t >= model.t[0]) & (s.t <= model.t[-1])
            outcome.best[j][covered] = np.interp(s.t[covered], model.t, model.y)
    system = fit.base_spec.units
    for m in fit.measures:
        outcome.measures[m.label] = (
            np.array([np.nan if k is None else _measure(runs.store, evaluations[k].key, m, system)
                      for k in best]),
            np.array([_measure(runs.store, p.key, m, system) for p in fit.points]))
    return outcome


def run_fit(fit: Fit, directory: str | Path, *, workers: int | None = None,
            scheduler: str | None = None, progress: Callable[[str], None] | None = None,
            command: list[str] | None = None) -> FitOutcome:
    """Run `fit` into `directory` (finished cases reused): the reference runs and the grid
    as one batch, then every fit's refinement at once (``search``), on `workers` local
    processes or the Dask cluster at `scheduler`; `progress` gets a line per step. Then
    write ``fit.nc`` and the report."""
    directory = Path(directory)
    say = progress or (lambda line: None)
    store = CaseStore(directory)
    references = {p.key: json.dumps(p.data) for p in fit.points if p.key is not None}
    grid = [to_values(fit, u) for u in grid_points(fit)]
    size = max(len(grid) + len(references), len(fit.points))
    with Executor(workers, scheduler, size=size) as executor:
        runs = Runs(fit, store, executor)
        say(f"first batch: {len(grid)} grid points, {len(references)} reference runs")
        runs.evaluate(grid, grid=True, extra=references)
        series = [_reference(fit, runs, p) for p in fit.points]
        try:
            comparisons = [Comparison(s, fit.window, fit.objective.norm, fit.objective.scale)
                           for s in series]
        except ValueError as exc:
            raise SpecError([("objective.scale", str(exc))], fit.source) from None
        results = refine_all(fit, runs, comparisons, say)

    outcome = _summary(fit, runs, comparisons, results, series, directory)
    outcome.dataset = write_fit_dataset(outcome, command)
    outcome.report = write_report(open_fit(directory), directory)
    return outcome
