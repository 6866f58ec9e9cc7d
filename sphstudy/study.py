"""Parameter studies: a base run spec, axes that sweep its fields, one result per case.

A study spec (YAML, schema ``schemas/study_spec.schema.json``) names a ``base`` run spec
(a path relative to the study file, or an inline mapping) and ``axes``, each a dotted
``field`` of the run spec with its ``values`` (or a ``linspace`` / ``logspace``). Axes
combine as a product; axes sharing a ``zip`` name are zipped (equal lengths) and act as
one axis of that product. Named ``cases`` (each a base of its own with fields ``set`` on
it) form one more dimension, ``case``, in front: a study over different scenes.

Every case is the base spec with its fields set, validated by ``parse_spec`` before
anything runs. Resolution rule: when a case's ``coupling.mode`` is not ``partial``,
``coupling.factor`` is dropped from it, so ``welded`` at every factor is one resolved
spec. Cases whose resolved specs are equal (``RunSpec.to_json()``) share one run; a
case's key is the first 16 hex digits of the sha256 of that JSON.

Execution (:func:`run_study`): each unique case runs :func:`sphstudy.runner.run` in a
worker process (a local process pool, or a Dask distributed cluster by address) and
writes ``DIR/cases/<key>.nc``; a case that raises writes ``DIR/cases/<key>.failed.json``
instead. A later run skips every case whose file opens with a ``status`` attribute
(``force`` redoes all), so an interrupted study loses at most its unfinished cases.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field as dc_field
from pathlib import Path
from typing import Annotated, Any, Union, get_args, get_origin

import multiprocessing
import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, model_validator

from .errors import SpecError, SpecProblems, from_validation_error
from .loading import load_yaml, parse_spec, read_text
from .spec import RunSpec
from .verification import MEASURES as VERIFICATION_MEASURES

__all__ = [
    "Axis",
    "Case",
    "Dimension",
    "Range",
    "Study",
    "StudyCase",
    "StudyOutcome",
    "StudySpec",
    "case_key",
    "case_outcome",
    "case_path",
    "expand_study",
    "failed_path",
    "load_study",
    "parse_study",
    "read_case_status",
    "running_cases",
    "run_case",
    "run_study",
]

#: Result attributes beyond the status that a study collects per case, with their long
#: names (the stability classification and measures, and verification errors).
CASE_MEASURES = {
    "classification": "stable, or unstable: the reason, step and time it was detected",
    "unstable_criterion": "the stability criterion that failed (empty when stable)",
    "detected_time": "simulated time at which the failed criterion was detected",
    "max_energy_error": "largest relative total-energy error seen",
    "closest_pair": "closest particle pair seen, in local particle spacings",
    "max_clumped_fraction": "largest fraction of particles seen in a clumped pair",
    "eos_limited": "particle evaluations where the EOS held eta below s eta = 1",
    **VERIFICATION_MEASURES,
}

#: Longest list of problems printed for failing cases (the rest are counted).
MAX_CASE_PROBLEMS = 40


# --- the study spec ------------------------------------------------------------


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Range(_Model):
    """`num` evenly spaced values from `start` to `stop`, both included."""

    start: float = Field(description="First value.")
    stop: float = Field(description="Last value.")
    num: Annotated[int, Field(ge=1)] = Field(description="Number of values (at least 1).")


class Axis(_Model):
    """One swept field: exactly one of `values`, `linspace` or `logspace`."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["values"]}, {"required": ["linspace"]},
                                     {"required": ["logspace"]}]}
    )

    field: str = Field(
        description="Dotted path of a run-spec field (`coupling.mode`, `coupling.factor`, "
        "`particles.nparticles`, `regions.projectile.velocity`, list items by index).",
        min_length=1,
    )
    values: list[Any] | None = Field(
        default=None, description="The values of the field, in order (any YAML values)."
    )
    linspace: Range | None = Field(
        default=None, description="Evenly spaced values from start to stop (numpy.linspace)."
    )
    logspace: Range | None = Field(
        default=None,
        description="Values evenly spaced in logarithm from start to stop, both positive and "
        "given as the values themselves, not exponents (numpy.geomspace).",
    )
    zip: str | None = Field(
        default=None,
        description="Zip group name: axes with the same name are zipped (equal lengths) and "
        "form one dimension of the study, named after the group; groups combine as a product.",
        pattern=r"^[A-Za-z][A-Za-z0-9_]*$",
    )

    @model_validator(mode="after")
    def _exactly_one_source(self) -> Axis:
        given = [n for n in ("values", "linspace", "logspace") if getattr(self, n) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of values, linspace or logspace"
                             + (f" (got {', '.join(given)})" if given else ""))
        if self.values is not None and not self.values:
            raise ValueError("empty axis: values is an empty list")
        if self.logspace is not None and not (self.logspace.start > 0 and self.logspace.stop > 0):
            raise ValueError("logspace start and stop must both be positive")
        return self

    def resolved_values(self) -> list[Any]:
        """The list of values this axis sweeps."""
        if self.values is not None:
            return list(self.values)
        if self.linspace is not None:
            r = self.linspace
            return [float(v) for v in np.linspace(r.start, r.stop, r.num)]
        r = self.logspace
        return [float(v) for v in np.geomspace(r.start, r.stop, r.num)]


class StudyCase(_Model):
    """One named scene of a study: a base run spec and fields set on it."""

    name: str = Field(description="Case name (the `case` coordinate of the dataset).",
                      pattern=r"^[A-Za-z][A-Za-z0-9_.+-]*$")
    base: str | dict[str, Any] | None = Field(
        default=None,
        description="Its base run spec (a path relative to the study file, or a mapping); "
        "absent means the study's `base`.",
    )
    set: dict[str, Any] = Field(
        default={}, description="Dotted run-spec fields and the values this case gives them."
    )


class StudySpec(_Model):
    """A parameter study: base run specs and the axes swept over them."""

    title: str = Field(default="sphstudy study", description="Title of the study and its dataset.")
    base: str | dict[str, Any] | None = Field(
        default=None,
        description="The base run spec: a path to a YAML run spec (relative to the study "
        "file), or the run spec itself as a mapping. Needed unless every case names its own.",
    )
    cases: list[StudyCase] = Field(
        default=[],
        description="Named scenes, each a base with fields set: the study's `case` "
        "dimension (different scenes in one study, such as a stability survey).",
    )
    axes: list[Axis] = Field(
        default=[],
        description="The swept fields. Axes combine as a product (with the cases, when "
        "given), except those sharing a `zip` name, which are zipped. When a case's "
        "`coupling.mode` is not `partial`, `coupling.factor` is dropped from it (so welded "
        "at every factor is one run).",
    )

    @model_validator(mode="after")
    def _something_to_run(self) -> StudySpec:
        problems = []
        if not self.axes and not self.cases:
            problems.append((("axes",), "give axes, cases or both"))
        if self.base is None:
            problems += [(("cases", i, "base"), "needs a base (the study has none)")
                         for i, c in enumerate(self.cases) if c.base is None]
            if not self.cases:
                problems.append((("base",), "Field required"))
        names: dict[str, int] = {}
        for i, c in enumerate(self.cases):
            if c.name in names:
                problems.append((("cases", i, "name"), f"{c.name!r} is also cases.{names[c.name]}"))
            names.setdefault(c.name, i)
        if problems:
            raise SpecProblems(problems)
        return self


# --- expansion -------------------------------------------------------------------


@dataclass
class Dimension:
    """One dimension of the study: a single axis, or a zip group of axes."""

    name: str
    fields: list[str]
    values: dict[str, list[Any]]  # field -> values along this dimension
    coords: dict[str, str]  # field -> coordinate name

    @property
    def size(self) -> int:
        return len(next(iter(self.values.values())))


@dataclass
class Case:
    """One point of the study grid and the run spec it resolves to."""

    index: tuple[int, ...]
    values: dict[str, Any]
    spec: RunSpec
    key: str
    data: dict[str, Any]  # the resolved run-spec mapping the spec was validated from

    def label(self) -> str:
        return ", ".join(f"{f}={_short(v)}" for f, v in self.values.items())


@dataclass
class Study:
    """An expanded study: its spec, dimensions and every case (duplicates included)."""

    spec: StudySpec
    source: str | None
    base: dict[str, Any]
    dims: list[Dimension]
    cases: list[Case]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(d.size for d in self.dims)

    def unique(self) -> dict[str, RunSpec]:
        """Key -> resolved spec of each distinct run, in first-case order."""
        out: dict[str, RunSpec] = {}
        for case in self.cases:
            out.setdefault(case.key, case.spec)
        return out

    def unique_cases(self) -> dict[str, Case]:
        """Key -> the first case of each distinct run."""
        out: dict[str, Case] = {}
        for case in self.cases:
            out.setdefault(case.key, case)
        return out


def _short(value: Any) -> str:
    text = json.dumps(value) if not isinstance(value, str) else value
    return text if len(text) <= 40 else text[:37] + "..."


def case_key(spec: RunSpec) -> str:
    """The key of a resolved spec: 16 hex digits of the sha256 of its JSON."""
    return hashlib.sha256(spec.to_json().encode()).hexdigest()[:16]


def _split(path: str) -> list[str | int]:
    return [int(p) if p.lstrip("-").isdigit() else p for p in path.split(".")]


def _unwrap(annotation: Any) -> list[Any]:
    """The concrete types an annotation can hold (Annotated, Optional and unions opened)."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _unwrap(get_args(annotation)[0])
    if origin is Union or str(origin) == "<class 'types.UnionType'>":
        return [t for arg in get_args(annotation) for t in _unwrap(arg) if t is not type(None)]
    return [annotation]


def _check_field_path(path: str, base: dict[str, Any]) -> str | None:
    """Why `path` is not a field of a run spec (None when it is one)."""
    parts = _split(path)
    if any(p == "" for p in parts):
        return "is not a dotted field path"
    types: list[Any] = [RunSpec]
    node: Any = base
    walked: list[str] = []
    for part in parts:
        here = ".".join(walked) or "the run spec"
        nxt: list[Any] = []
        found_any = False
        for t in types:
            origin = get_origin(t)
            if isinstance(t, type) and issubclass(t, BaseModel):
                for name, info in t.model_fields.items():
                    if part in (name, info.alias):
                        nxt.extend(_unwrap(info.annotation))
                        found_any = True
            elif origin is dict:
                if isinstance(node, dict) and part in node:
                    nxt.extend(_unwrap(get_args(t)[1]))
                    found_any = True
            elif origin is list:
                if isinstance(part, int) and isinstance(node, list) and -len(node) <= part < len(node):
                    nxt.extend(_unwrap(get_args(t)[0]))
                    found_any = True
        if not found_any:
            if any(get_origin(t) is dict for t in types):
                known = ", ".join(repr(k) for k in node) if isinstance(node, dict) else "none"
                return f"unknown entry {part!r} in {here} (the base spec has: {known})"
            if any(get_origin(t) is list for t in types):
                size = len(node) if isinstance(node, list) else 0
                return f"{part!r} is not an index of {here} (the base spec has {size} items)"
            names = sorted({n for t in types if isinstance(t, type) and issubclass(t, BaseModel)
                            for n, i in t.model_fields.items() for n in [i.alias or n]})
            if names:
                return f"unknown field {part!r} in {here} (known: {', '.join(names)})"
            return f"{here} is a value, it has no field {part!r}"
        types = nxt
        walked.append(str(part))
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int) and -len(node) <= part < len(node):
            node = node[part]
        else:
            node = None
    return None


def _set(data: dict[str, Any], path: str, value: Any) -> None:
    *parents, last = _split(path)
    node: Any = data
    for part in parents:
        if isinstance(node, dict):
            if not isinstance(node.get(part), (dict, list)):
                node[part] = {}
            node = node[part]
        else:
            node = node[part]
    node[last] = copy.deepcopy(value)


def _resolve(data: dict[str, Any]) -> dict[str, Any]:
    """Apply the resolution rule: no `coupling.factor` unless the mode is `partial`."""
    coupling = data.get("coupling")
    if isinstance(coupling, dict) and coupling.get("mode") != "partial":
        coupling.pop("factor", None)
    return data


_RESERVED = {"time", "region", "axis", "group", "group_pair", "count", "component", "case"}


def _dimension_names(spec: StudySpec) -> tuple[list[tuple[str, list[int]]], dict[str, str]]:
    """[(dimension name, axis indexes)] and field -> coordinate name."""
    groups: list[tuple[str | None, list[int]]] = []
    by_zip: dict[str, int] = {}
    for i, axis in enumerate(spec.axes):
        if axis.zip is None:
            groups.append((None, [i]))
        elif axis.zip in by_zip:
            groups[by_zip[axis.zip]][1].append(i)
        else:
            by_zip[axis.zip] = len(groups)
            groups.append((axis.zip, [i]))
    fields = [a.field for a in spec.axes]
    last = [f.split(".")[-1] for f in fields]
    zip_names = set(by_zip)
    coord: dict[str, str] = {}
    for f, short in zip(fields, last):
        clash = (last.count(short) > 1 or short in _RESERVED or short.isdigit()
                 or (short in zip_names and not any(
                     a.zip == short and a.field == f for a in spec.axes)))
        coord[f] = f.replace(".", "_") if clash else short
    dims = []
    for name, members in groups:
        dims.append((name if name is not None else coord[spec.axes[members[0]].field], members))
    return dims, coord


def expand_study(spec: StudySpec, base: dict[str, Any] | None, source: str | None = None,
                 case_bases: list[dict[str, Any]] | None = None) -> Study:
    """Every case of `spec` over the `base` run-spec mapping (and the bases of its named
    cases, `case_bases`, one per `spec.cases`); a `SpecError` lists all problems."""
    problems: list[tuple[str, str]] = []
    case_bases = case_bases or []
    bases = case_bases or [base]
    for i, entry in enumerate(spec.cases):
        for f in entry.set:
            reason = _check_field_path(f, case_bases[i])
            if reason:
                problems.append((f"cases.{i}.set", f"{f}: {reason}"))
    seen_fields: dict[str, int] = {}
    for i, axis in enumerate(spec.axes):
        reason = next(filter(None, (_check_field_path(axis.field, b) for b in bases)), None)
        if reason:
            problems.append((f"axes.{i}.field", f"{axis.field}: {reason}"))
        if axis.field in seen_fields:
            problems.append((f"axes.{i}.field",
                             f"{axis.field} is already swept by axes.{seen_fields[axis.field]}"))
        seen_fields.setdefault(axis.field, i)
    dim_groups, coord = _dimension_names(spec)
    for name, members in dim_groups:
        lengths = {spec.axes[i].field: len(spec.axes[i].resolved_values()) for i in members}
        if len(set(lengths.values())) > 1:
            detail = ", ".join(f"{f} has {n}" for f, n in lengths.items())
            problems.append((f"axes.{members[0]}.zip",
                             f"zipped axes of {name!r} must have equal lengths ({detail})"))
    if problems:
        raise SpecError(problems, source)

    dims = [Dimension(name, [spec.axes[i].field for i in members],
                      {spec.axes[i].field: spec.axes[i].resolved_values() for i in members},
                      {spec.axes[i].field: coord[spec.axes[i].field] for i in members})
            for name, members in dim_groups]
    order = [a.field for a in spec.axes]
    if spec.cases:
        dims.insert(0, Dimension("case", ["case"], {"case": [c.name for c in spec.cases]},
                                 {"case": "case"}))
        order.insert(0, "case")
    cases: list[Case] = []
    case_problems: dict[tuple[str, str], None] = {}
    for index in itertools.product(*(range(d.size) for d in dims)):
        values = {f: d.values[f][k] for d, k in zip(dims, index) for f in d.fields}
        values = {f: values[f] for f in order}
        if spec.cases:
            entry = spec.cases[index[0]]
            data = copy.deepcopy(case_bases[index[0]])
            for f, v in entry.set.items():
                _set(data, f, v)
        else:
            data = copy.deepcopy(base)
        for f, v in values.items():
            if f != "case":
                _set(data, f, v)
        _resolve(data)
        label = ", ".join(f"{f}={_short(v)}" for f, v in values.items())
        try:
            run_spec = parse_spec(data)
        except SpecError as exc:
            for path, reason in exc.problems:
                case_problems.setdefault((path, f"case {label}: {reason}"), None)
            continue
        cases.append(Case(tuple(index), values, run_spec, case_key(run_spec), data))
    if case_problems:
        items = list(case_problems)
        if len(items) > MAX_CASE_PROBLEMS:
            items = items[:MAX_CASE_PROBLEMS] + [("", f"... and {len(items) - MAX_CASE_PROBLEMS} "
                                                      "more problems in other cases")]
        raise SpecError(items, source)
    return Study(spec, source, base, dims, cases)


def _load_base(ref: str | dict[str, Any], base_dir: str | Path | None, source: str | None,
               loc: str) -> dict[str, Any]:
    """A base run-spec mapping from a path (relative to `base_dir`) or a mapping, checked
    to be a valid spec itself (its own errors name its own file)."""
    if not isinstance(ref, str):
        return copy.deepcopy(ref)
    base_path = Path(base_dir or ".") / ref
    base_source = str(base_path)
    base = load_yaml(read_text(base_path, "run spec"), base_source)
    if not isinstance(base, dict):
        raise SpecError([(loc, f"{base_source} does not hold a mapping of spec fields")], source)
    try:
        parse_spec(_resolve(copy.deepcopy(base)), base_source)
    except SpecError as exc:
        raise SpecError([(loc, line) for line in exc.lines()], source) from None
    return base


def parse_study(data: Any, source: str | None = None, base_dir: str | Path | None = None) -> Study:
    """Validate and expand already-parsed study data; `base_dir` resolves base paths."""
    if not isinstance(data, dict):
        what = "the file is empty" if data is None else f"got a {type(data).__name__}"
        raise SpecError([("", f"expected a mapping of study fields at top level; {what}")], source)
    try:
        spec = StudySpec.model_validate(data)
    except pydantic.ValidationError as exc:
        raise from_validation_error(exc, source, data) from None
    base = None if spec.base is None else _load_base(spec.base, base_dir, source, "base")
    loaded: dict[str, dict[str, Any]] = {}  # cases sharing a base file read it once
    case_bases = []
    for i, entry in enumerate(spec.cases):
        if entry.base is None:
            case_bases.append(copy.deepcopy(base))
        elif isinstance(entry.base, str):
            if entry.base not in loaded:
                loaded[entry.base] = _load_base(entry.base, base_dir, source, f"cases.{i}.base")
            case_bases.append(copy.deepcopy(loaded[entry.base]))
        else:
            case_bases.append(_load_base(entry.base, base_dir, source, f"cases.{i}.base"))
    return expand_study(spec, base, source, case_bases)


def load_study(path: str | Path) -> Study:
    """Read, validate and expand a YAML study spec; a `SpecError` names every problem."""
    source = str(path)
    text = read_text(path, "study")
    return parse_study(load_yaml(text, source), source, Path(path).parent)


# --- execution -------------------------------------------------------------------


def case_path(directory: str | Path, key: str) -> Path:
    """Where the result of case `key` goes in a study directory."""
    return Path(directory) / "cases" / f"{key}.nc"


def failed_path(directory: str | Path, key: str) -> Path:
    """Where the failure record of case `key` goes (a case that raised)."""
    return Path(directory) / "cases" / f"{key}.failed.json"


def read_case_status(path: str | Path) -> dict[str, Any] | None:
    """The summary attrs of a finished case file, or None if it is missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        import netCDF4

        with netCDF4.Dataset(path) as ds:
            attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
            if "history" not in ds.groups:
                return None
    except Exception:
        return None
    if "status" not in attrs:
        return None
    out = {k: attrs.get(k) for k in ("status", "reason", "steps", "wall_time",
                                     "particle_steps_per_second", "end_time")}
    out.update({k: attrs[k] for k in CASE_MEASURES if k in attrs})
    out["status"] = str(out["status"])
    return out


def progress_path(output: Path) -> Path:
    """Where a running case reports how far it is (removed when the case ends)."""
    return output.with_name(output.stem + ".progress.json")


class _ProgressFile:
    """Runner progress callback writing ``{"t", "max_time", "step"}`` at most twice a second."""

    def __init__(self, path: Path):
        self.path = path
        self.last = 0.0

    def __call__(self, state: Any, max_time: float) -> None:
        now = time.monotonic()
        if now - self.last < 0.5:
            return
        self.last = now
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"t": state.t, "max_time": max_time, "step": state.step}))
        os.replace(tmp, self.path)


def running_cases(directory: str | Path) -> dict[str, float]:
    """Fraction of simulated time done by each case running now (from its progress file)."""
    out = {}
    for path in sorted((Path(directory) / "cases").glob("*.progress.json")):
        try:
            data = json.loads(path.read_text())
            out[path.name.split(".")[0]] = data["t"] / data["max_time"]
        except (OSError, ValueError, KeyError, ZeroDivisionError):
            continue  # just removed, or being replaced
    return out


def run_case(spec_data: str, output: str) -> dict[str, Any]:
    """Worker function: run the case whose resolved run-spec mapping is the JSON text
    `spec_data` to `output`; never raises (a failure is returned).

    An exception is recorded beside `output` as ``<key>.failed.json``; an unstable run
    keeps its result file (status ``unstable``).
    """
    from .runner import restart_path, run

    output_path = Path(output)
    failed = output_path.with_name(output_path.stem + ".failed.json")
    running = progress_path(output_path)
    report = _ProgressFile(running)
    try:
        spec = parse_spec(json.loads(spec_data))
        resume = restart_path(output_path).exists()
        try:
            tree = run(spec, output_path, overwrite=True, resume=resume, progress=report,
                       command=["sphstudy", "study", f"case {output_path.stem}"])
        except SpecError:
            if not resume:
                raise
            restart_path(output_path).unlink(missing_ok=True)  # a dump we cannot use
            tree = run(spec, output_path, overwrite=True, progress=report,
                       command=["sphstudy", "study", f"case {output_path.stem}"])
        running.unlink(missing_ok=True)
        failed.unlink(missing_ok=True)
        a = tree.attrs
        return {"status": str(a["status"]), "reason": str(a["reason"]), "steps": int(a["steps"]),
                "wall_time": float(a["wall_time"]),
                "particle_steps_per_second": float(a["particle_steps_per_second"])}
    except BaseException as exc:  # noqa: BLE001 -- any failure is the case's result
        if isinstance(exc, KeyboardInterrupt):
            raise
        running.unlink(missing_ok=True)
        reason = f"{type(exc).__name__}: {exc}"
        record = {"status": "failed", "reason": reason, "traceback": traceback.format_exc()}
        tmp = failed.with_name(f".{failed.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(record, indent=2), encoding="utf-8")
        os.replace(tmp, failed)
        return {"status": "failed", "reason": reason}


def _set_numba_threads(value: str | None) -> str | None:
    previous = os.environ.get("NUMBA_NUM_THREADS")
    if value is None:
        os.environ.pop("NUMBA_NUM_THREADS", None)
    else:
        os.environ["NUMBA_NUM_THREADS"] = value
    return previous


@dataclass
class StudyOutcome:
    """What a study run did: counts, per-key results and the dataset path."""

    ran: int = 0
    skipped: int = 0
    failed: int = 0
    unstable: int = 0
    results: dict[str, dict[str, Any]] = dc_field(default_factory=dict)
    dataset: Path | None = None

    @property
    def total(self) -> int:
        return len(self.results)


def run_study(
    study: Study,
    directory: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: Callable[[int, int, str, dict[str, Any]], None] | None = None,
    collect: bool = True,
    command: list[str] | None = None,
) -> StudyOutcome:
    """Run every unique case of `study` into `directory` and collect ``study.nc``.

    `workers` processes in a local pool (default ``os.cpu_count()``; each gets
    ``NUMBA_NUM_THREADS=1`` when there is more than one), or the Dask cluster at
    `scheduler`. Finished cases are skipped unless `force`. `progress(done, total, key,
    result)` is called as each case finishes (skipped ones first).
    """
    directory = Path(directory)
    (directory / "cases").mkdir(parents=True, exist_ok=True)
    unique = study.unique()
    outcome = StudyOutcome()
    todo: dict[str, RunSpec] = {}
    total = len(unique)
    done = 0
    for key, spec in unique.items():
        status = None if force else read_case_status(case_path(directory, key))
        if status is not None:
            outcome.skipped += 1
            outcome.results[key] = status
            done += 1
            if progress:
                progress(done, total, key, status)
        else:
            if force:
                from .runner import restart_path

                restart_path(case_path(directory, key)).unlink(missing_ok=True)
            todo[key] = spec

    def finished(key: str, result: dict[str, Any]) -> None:
        nonlocal done
        done += 1
        outcome.ran += 1
        outcome.results[key] = result
        if progress:
            progress(done, total, key, result)

    if todo:
        firsts = study.unique_cases()
        jobs = {key: (json.dumps(firsts[key].data), str(case_path(directory, key))) for key in todo}
        if scheduler:
            _run_dask(scheduler, jobs, finished)
        else:
            _run_pool(workers, jobs, finished)
    for result in outcome.results.values():
        outcome.failed += result["status"] == "failed"
        outcome.unstable += result["status"] == "unstable"
    outcome.results = {key: outcome.results[key] for key in unique}
    if collect:
        from .collect import write_study_dataset

        outcome.dataset = write_study_dataset(study, directory, command=command)
    return outcome


def _run_pool(workers: int | None, jobs: dict[str, tuple[str, str]], finished) -> None:
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    # Spawned workers start a fresh interpreter, so numba reads NUMBA_NUM_THREADS at import.
    previous = _set_numba_threads("1") if workers > 1 else os.environ.get("NUMBA_NUM_THREADS")
    try:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(run_case, *args): key for key, args in jobs.items()}
            try:
                for future in as_completed(futures):
                    key = futures[future]
                    try:
                        result = future.result()
                    except Exception as exc:  # the worker process itself died
                        result = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
                        _record_failure(jobs[key][1], result["reason"])
                    finished(key, result)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    finally:
        _set_numba_threads(previous)


def _record_failure(output: str, reason: str) -> None:
    failed = Path(output).with_name(Path(output).stem + ".failed.json")
    failed.write_text(json.dumps({"status": "failed", "reason": reason}, indent=2),
                      encoding="utf-8")


def _run_dask(address: str, jobs: dict[str, tuple[str, str]], finished) -> None:
    from distributed import Client, as_completed as dask_completed

    with Client(address) as client:
        futures = {client.submit(run_case, *args, key=f"sphstudy-case-{key}", pure=False): key
                   for key, args in jobs.items()}
        for future in dask_completed(list(futures)):
            key = futures[future]
            try:
                result = future.result()
            except Exception as exc:
                result = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
                _record_failure(jobs[key][1], result["reason"])
            finished(key, result)


def case_outcome(directory: str | Path, key: str) -> dict[str, Any]:
    """The status of case `key` in `directory`: its result file's summary, or its failure."""
    status = read_case_status(case_path(directory, key))
    if status is not None:
        return status
    failed = failed_path(directory, key)
    if failed.is_file():
        try:
            record = json.loads(failed.read_text(encoding="utf-8"))
            return {"status": "failed", "reason": str(record.get("reason", ""))}
        except (OSError, ValueError):
            pass
    return {"status": "missing", "reason": "the case has not run (or did not finish)"}


