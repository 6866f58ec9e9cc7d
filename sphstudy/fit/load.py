"""Reading a fit spec and checking everything it refers to before anything runs.

The base run spec must be valid with each parameter at each of its bounds and at the
middle (the others at their middles), the parameter must change the run, the objective
and measures must be recorded by the model and the reference run, and a reference
file must hold the columns named, in units of the objective's dimension, over times the
model covers. Every problem is reported at once, each at its field path, as a
:class:`~sphstudy.spec.SpecError`.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..spec import RunSpec, SpecError
from ..spec.loading import load_yaml, not_a_regular_file, parse_spec, read_text, validate_mapping
from ..study.expand import (Dimension, field_path_problem, load_base, set_field, split_path, case_key,
                            expand_study)
from ..study.spec import StudySpec
from .quantities import UnitsError, conversion_factor
from .records import read_record
from .selection import Series, check_selection, quantity, resolve
from .spec import FitSpec, Measure, Objective

__all__ = ["Fit", "FitParameter", "ReferencePoint", "load_fit", "parse_fit"]

#: Fewest reference samples inside the window.
MIN_SAMPLES = 3


@dataclass(frozen=True)
class FitParameter:
    """A fitted field; the search works in ``u`` in [0, 1] across its bounds."""

    field: str
    lo: float
    hi: float

    def value(self, u: float) -> float:
        """The field's value at `u`, rounded to 1e-12 of the bounds' width: exactly lo at
        0, hi at 1 and a round grid value (factor 0, not -1.1e-16, a different run) where
        the bounds make one."""
        digits = 12 - math.floor(math.log10(self.width))
        return round(self.lo + (self.hi - self.lo) * u, digits) + 0.0  # + 0.0: no -0.0

    @property
    def width(self) -> float:
        return self.hi - self.lo


@dataclass
class ReferencePoint:
    """One fit's reference: a run (`key`, `data`, `spec`) or a file's `series`; the
    points of reference axes come in the order of their product."""

    values: dict[str, Any]  # reference-axis field -> value
    key: str | None = None
    data: dict[str, Any] | None = None
    spec: RunSpec | None = None
    series: Series | None = None


@dataclass
class Fit:
    """A checked fit: the base spec, parameters, resolved objective and measures, and one
    reference point per fit (a product over `dims`, the reference axes)."""

    spec: FitSpec
    source: str | None
    base: dict[str, Any]
    base_spec: RunSpec
    parameters: list[FitParameter]
    objective: Objective
    measures: list[Measure]
    points: list[ReferencePoint]
    dims: list[Dimension]
    window: tuple[float, float] | None  # None: every sample of the reference

    @property
    def grid(self) -> list[int]:
        return self.spec.search.points(len(self.parameters))

    def model(self, values: tuple[float, ...]) -> tuple[str, str]:
        """(case key, run-spec JSON) of the model with the parameters at `values`; a
        `SpecError` when that spec is invalid."""
        data = _with_values(self.base, self.parameters, values)
        return case_key(parse_spec(data)), json.dumps(data)


def _with_values(base: dict[str, Any], parameters: list[FitParameter],
                 values: tuple[float, ...]) -> dict[str, Any]:
    data = copy.deepcopy(base)
    for p, v in zip(parameters, values):
        set_field(data, p.field, float(v))
    return data


def _get(data: Any, path: str) -> Any:
    for part in split_path(path):
        if isinstance(data, dict):
            data = data.get(part)
        elif isinstance(data, list) and isinstance(part, int) and -len(data) <= part < len(data):
            data = data[part]
        else:
            return None
    return data


def _check_parameters(base: dict[str, Any], parameters: list[FitParameter]) -> list:
    problems = []
    for i, p in enumerate(parameters):
        reason = field_path_problem(p.field, base)
        current = None if reason else _get(base, p.field)
        if current is not None and (isinstance(current, bool)
                                    or not isinstance(current, (int, float))):
            hint = f" (fit one item: {p.field}.0)" if isinstance(current, list) else ""
            reason = f"is a {type(current).__name__}, not a number{hint}"
        if reason:
            problems.append((f"parameters.{i}.field", f"{p.field}: {reason}"))
    if problems:
        return problems
    middle = [p.lo + p.width / 2 for p in parameters]  # (lo + hi) / 2 may overflow
    for i, p in enumerate(parameters):
        keys = {}
        for label, value in (("lower bound", p.lo), ("upper bound", p.hi), ("middle", middle[i])):
            values = tuple(value if k == i else m for k, m in enumerate(middle))
            try:
                keys[label] = case_key(parse_spec(_with_values(base, parameters, values)))
            except SpecError as exc:
                problems += [(f"parameters.{i}.bounds",
                              f"{p.field} = {value:g} ({label}) makes the base spec invalid: "
                              + ": ".join(filter(None, (path, why))))
                             for path, why in exc.problems]
        if len(keys) == 3 and keys["lower bound"] == keys["upper bound"]:
            problems.append((f"parameters.{i}.field", f"{p.field} does not change the run (the "
                             "case key is the same at both bounds: another field overrides it)"))
    return problems


def _under_reference(path: str) -> str:
    if path.startswith("axes"):
        return f"reference.{path}"
    return f"reference.run.{path}" if path else "reference.run"


def _run_spec(ref: str | dict[str, Any], base_dir: Path, source: str | None,
              loc: str) -> tuple[dict[str, Any], RunSpec]:
    """A run-spec mapping (a file's, or given inline) and its spec; problems under `loc`."""
    data = load_base(ref, base_dir, source, loc)
    try:
        return data, parse_spec(data)
    except SpecError as exc:  # an inline mapping: its paths are under `loc`
        raise SpecError([(".".join(filter(None, (loc, p))), r) for p, r in exc.problems],
                        source) from None


def _reference_points(spec: FitSpec, base_dir: Path, source: str | None
                      ) -> tuple[list[ReferencePoint], list[Dimension]]:
    ref, run = _run_spec(spec.reference.run, base_dir, source, "reference.run")
    if not spec.reference.axes:
        return [ReferencePoint({}, case_key(run), ref, run)], []
    try:
        study = expand_study(StudySpec(title=spec.title, base=ref, axes=spec.reference.axes),
                             ref, source)
    except SpecError as exc:
        raise SpecError([(_under_reference(p), r) for p, r in exc.problems], source) from None
    points = [ReferencePoint(c.values, c.key, c.data, c.spec) for c in study.cases]
    return points, study.dims


def _file_series(spec: FitSpec, base_dir: Path, system: str, problems: list) -> Series | None:
    ref = spec.reference
    path = base_dir / ref.file
    reason = not_a_regular_file(path, "record")
    if reason is not None:  # /dev/stdin would block, /dev/zero never end
        problems.append(("reference.file", f"{path}: {reason}"))
        return None
    columns, found = read_record(path, ref.time, ref.value)
    problems += found
    if found:
        return None
    factors = {}
    for role, what in (("time", "time"), ("value", quantity(spec.objective))):
        try:
            factors[role] = conversion_factor(columns[role][1], system, what)
        except UnitsError as exc:
            problems.append((f"reference.{role}.units", str(exc)))
    if len(factors) < 2:
        return None
    t = columns["time"][0] * factors["time"]
    y = columns["value"][0] * factors["value"]
    if not (np.isfinite(t).all() and np.isfinite(y).all() and (np.diff(t) > 0).all()):
        problems.append(("reference.file", f"{path}: times must increase and every value be "
                                           "a finite number"))
        return None
    return Series(t, y)


def _check_window(spec: FitSpec, model_end: float, reference: tuple[float, float],
                  series: Series | None) -> list:
    """Problems with the compared times: inside the run and the reference, enough samples."""
    obj = spec.objective
    t0, t1 = obj.window if obj.window is not None else reference
    hint = "" if obj.window is not None else " (give a window inside it)"
    problems = []
    if t0 < 0:
        problems.append(("objective.window", f"the compared times start at {t0:g} s, before "
                                             f"the run does (t = 0){hint}"))
    if t1 > model_end * (1 + 1e-9):
        problems.append(("objective.window", f"the compared times end at {t1:g} s, after the "
                                             f"model's control.max_time ({model_end:g} s){hint}"))
    if obj.window is not None and (t0 < reference[0] or t1 > reference[1] * (1 + 1e-9)):
        problems.append(("objective.window", f"the window [{t0:g}, {t1:g}] is not inside the "
                                             f"reference's times [{reference[0]:g}, "
                                             f"{reference[1]:g}]"))
    if series is not None and not problems:
        inside = series.y[(series.t >= t0) & (series.t <= t1)]
        if len(inside) < MIN_SAMPLES:
            problems.append(("objective.window", f"{len(inside)} reference samples in "
                                                 f"[{t0:g}, {t1:g}]; at least {MIN_SAMPLES} "
                                                 "are needed"))
        elif obj.scale == "relative" and not np.any(inside):
            problems.append(("objective.scale", "the reference is zero over the window: "
                                                "use scale: absolute"))
    return problems


def parse_fit(data: Any, source: str | None = None, base_dir: str | Path | None = None) -> Fit:
    """Validate already-parsed fit data and everything it names; `base_dir` resolves the
    paths in it. A `SpecError` lists every problem."""
    spec = validate_mapping(FitSpec, data, source, "fit")
    base_dir = Path(base_dir or ".")
    base, base_spec = _run_spec(spec.base, base_dir, source, "base")
    parameters = [FitParameter(p.field, *p.bounds) for p in spec.parameters]
    problems = _check_parameters(base, parameters)

    selections = [("objective", spec.objective),
                  *((f"measures.{i}", m) for i, m in enumerate(spec.measures))]
    model_problems = [found for loc, sel in selections
                      for found in check_selection(sel, base_spec, loc, "model")]
    problems += model_problems
    resolved = [resolve(sel, base_spec) for _, sel in selections] if not model_problems else []

    points: list[ReferencePoint] = []
    dims: list[Dimension] = []
    series = None
    model_end = base_spec.control.max_time
    if spec.reference.run is not None:
        try:
            points, dims = _reference_points(spec, base_dir, source)
        except SpecError as exc:
            problems += exc.problems
        if points:
            for (loc, _), sel in zip(selections, resolved):
                problems += check_selection(sel, points[0].spec, loc, "reference")
            reference_times = (0.0, min(p.spec.control.max_time for p in points))
    elif not model_problems:
        series = _file_series(spec, base_dir, base_spec.units, problems)
        if series is not None:
            points = [ReferencePoint({}, series=series)]
            reference_times = (float(series.t[0]), float(series.t[-1]))
    if points:
        problems += _check_window(spec, model_end, reference_times, series)
    if problems:
        raise SpecError(list(dict.fromkeys(problems)), source)
    window = spec.objective.window
    if window is None and series is not None:
        window = reference_times
    return Fit(spec, source, base, base_spec, parameters, resolved[0], resolved[1:], points,
               dims, None if window is None else (float(window[0]), float(window[1])))


def load_fit(path: str | Path) -> Fit:
    """Read and check a YAML fit spec; a `SpecError` names every problem."""
    source = str(path)
    return parse_fit(load_yaml(read_text(path, "fit"), source), source, Path(path).parent)
