"""Expansion of a study into its cases, each a validated run spec with a key.

Every case is the base spec with its fields set, validated by ``parse_spec`` before
anything runs. Cases whose specs are the same run (equal ``RunSpec.canonical_json()``,
in which the coupling is its normalised table) share one run; a case's key is the first
16 hex digits of the sha256 of that JSON.

The cases are counted, from the sizes of the axes, before any is made: a study of more
than `MAX_CASES` is refused, and of more than a caller's `max_cases` a `TooManyCases`.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel

from ..spec import RunSpec, SpecError
from ..spec.errors import format_path
from ..spec.loading import load_yaml, parse_spec, read_text, validate_mapping
from ..spec.types import json_problems
from .spec import StudySpec

#: Longest list of problems printed for failing cases (the rest are counted).
MAX_CASE_PROBLEMS = 40
#: Most cases a study may have, whatever the caller allows: a million run specs take
#: minutes to validate and gigabytes to hold.
MAX_CASES = 1_000_000


class TooManyCases(SpecError):
    """A study of more cases than the caller allows (`max_cases`): `count` says how many,
    so that the caller can ask before expanding and running them."""

    def __init__(self, count: int, limit: int, source: str | None = None):
        self.count = count
        self.limit = limit
        super().__init__([("axes", _too_many(count, limit))], source)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.count, self.limit, self.source))


def _too_many(count: int, limit: int) -> str:
    return f"the axes give {_count_text(count)} cases, more than the limit of {limit}"


def _count_text(count: int) -> str:
    """`count` as `1.2e+12` when large; exact for any int (float() would overflow)."""
    if count < 10**6:
        return str(count)
    exponent = int(math.log10(count))  # log10 takes ints of any size
    exponent += (10 ** (exponent + 1) <= count) - (10**exponent > count)
    return f"{count // 10 ** (exponent - 1) / 10:.1f}e+{exponent:02d}"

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
    data: dict[str, Any]  # the run-spec mapping the spec was validated from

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
        """Key -> spec of each distinct run, in first-case order."""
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
    text = json.dumps(value) if not isinstance(value, str) else value  # values are JSON
    return text if len(text) <= 40 else text[:37] + "..."


def case_key(spec: RunSpec) -> str:
    """The key of a run: 16 hex digits of the sha256 of its canonical JSON."""
    return hashlib.sha256(spec.canonical_json().encode()).hexdigest()[:16]


_INDEX = re.compile(r"-?[0-9]{1,18}")


def split_path(path: str) -> list[str | int]:
    """The parts of a dotted field path, list indexes (ASCII digits) as integers."""
    return [int(p) if _INDEX.fullmatch(p) else p for p in path.split(".")]


def _unwrap(annotation: Any) -> list[Any]:
    """The concrete types an annotation can hold (Annotated, Optional and unions opened)."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _unwrap(get_args(annotation)[0])
    if origin is Union or str(origin) == "<class 'types.UnionType'>":
        return [t for arg in get_args(annotation) for t in _unwrap(arg) if t is not type(None)]
    return [annotation]


def field_path_problem(path: str, base: dict[str, Any]) -> str | None:
    """Why `path` is not a field of a run spec (None when it is one)."""
    parts = split_path(path)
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


def set_field(data: dict[str, Any], path: str, value: Any) -> None:
    """Set `value` (a copy) at the dotted `path` of a run-spec mapping, making the
    mappings on the way; a `SpecError` at `path` where a list or a value is in the way
    (another field set before made it so)."""
    *parents, last = split_path(path)
    node: Any = data
    for depth, part in enumerate(parents):
        if isinstance(node, dict):
            if not isinstance(node.get(part), (dict, list)):
                node[part] = {}
            node = node[part]
        elif _is_index(node, part):
            node = node[part]
        else:
            raise _in_the_way(path, parents[:depth], node, part)
    if not (isinstance(node, dict) or _is_index(node, last)):
        raise _in_the_way(path, parents, node, last)
    node[last] = copy.deepcopy(value)


def _is_index(node: Any, part: str | int) -> bool:
    return isinstance(node, list) and isinstance(part, int) and -len(node) <= part < len(node)


def _in_the_way(path: str, walked: list[str | int], node: Any, part: str | int) -> SpecError:
    where = format_path(walked) or "the run spec"
    if isinstance(node, list):
        what = f"a list of {len(node)} items, which has no item {part!r}"
    else:
        what = f"a {type(node).__name__}, which has no field {part!r}"
    return SpecError([(path, f"cannot be set: {where} is {what}")])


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


def count_cases(spec: StudySpec) -> int:
    """How many cases `spec` has (duplicates included), from the sizes of its axes and
    its named cases, without making any value."""
    count = max(len(spec.cases), 1)
    for _, members in _dimension_names(spec)[0]:
        count *= spec.axes[members[0]].size
    return count


def _check_count(spec: StudySpec, source: str | None, max_cases: int | None) -> None:
    count = count_cases(spec)
    if count > MAX_CASES:
        raise SpecError([("axes", _too_many(count, MAX_CASES) + " cases a study may have")],
                        source)
    if max_cases is not None and count > max_cases:
        raise TooManyCases(count, max_cases, source)


def expand_study(spec: StudySpec, base: dict[str, Any] | None, source: str | None = None,
                 case_bases: list[dict[str, Any]] | None = None, *,
                 max_cases: int | None = None) -> Study:
    """Every case of `spec` over the `base` run-spec mapping (and the bases of its named
    cases, `case_bases`, one per `spec.cases`); a `SpecError` lists all problems.

    More than `max_cases` cases (when given) is a `TooManyCases`, more than `MAX_CASES`
    a `SpecError`, both before any case is made."""
    problems: list[tuple[str, str]] = []
    case_bases = case_bases or []
    bases = case_bases or [base]
    for i, entry in enumerate(spec.cases):
        for f in entry.set:
            reason = field_path_problem(f, case_bases[i])
            if reason:
                problems.append((f"cases.{i}.set", f"{f}: {reason}"))
    seen_fields: dict[str, int] = {}
    for i, axis in enumerate(spec.axes):
        reason = next(filter(None, (field_path_problem(axis.field, b) for b in bases)), None)
        if reason:
            problems.append((f"axes.{i}.field", f"{axis.field}: {reason}"))
        if axis.field in seen_fields:
            problems.append((f"axes.{i}.field",
                             f"{axis.field} is already swept by axes.{seen_fields[axis.field]}"))
        seen_fields.setdefault(axis.field, i)
    dim_groups, coord = _dimension_names(spec)
    for name, members in dim_groups:
        lengths = {spec.axes[i].field: spec.axes[i].size for i in members}
        if len(set(lengths.values())) > 1:
            detail = ", ".join(f"{f} has {n}" for f, n in lengths.items())
            problems.append((f"axes.{members[0]}.zip",
                             f"zipped axes of {name!r} must have equal lengths ({detail})"))
    if problems:
        raise SpecError(problems, source)
    _check_count(spec, source, max_cases)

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
        label = ", ".join(f"{f}={_short(v)}" for f, v in values.items())
        try:
            data = _case_data(spec, index, values, base, case_bases)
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


def _case_data(spec: StudySpec, index: tuple[int, ...], values: dict[str, Any],
               base: dict[str, Any] | None, case_bases: list[dict[str, Any]]) -> dict[str, Any]:
    """The run-spec mapping of one case: its base with the case's and the axes' fields set."""
    if spec.cases:
        data = copy.deepcopy(case_bases[index[0]])
        for f, v in spec.cases[index[0]].set.items():
            set_field(data, f, v)
    else:
        data = copy.deepcopy(base)
    for f, v in values.items():
        if f != "case":
            set_field(data, f, v)
    return data


def load_base(ref: str | dict[str, Any], base_dir: str | Path | None, source: str | None,
              loc: str) -> dict[str, Any]:
    """A base run-spec mapping from a path (relative to `base_dir`) or a mapping; a file
    is checked to be a valid spec itself, its problems (naming it) put under `loc`.
    Either must hold only what JSON can (it is sent to workers as JSON)."""
    if isinstance(ref, str):
        path = Path(base_dir or ".") / ref
        base_source: str | None = str(path)
        base = _base_file(path, source, loc)
    else:
        base_source, base = None, copy.deepcopy(ref)
    problems = [(_under(loc, base_source, inner), reason)
                for inner, reason in json_problems(base)]
    if problems:
        raise SpecError(problems, source)
    return base


def _base_file(path: Path, source: str | None, loc: str) -> dict[str, Any]:
    """The mapping of the run-spec file `path`, valid as a spec; its problems under `loc`."""
    base_source = str(path)
    try:
        base = load_yaml(read_text(path, "run spec"), base_source)
        if not isinstance(base, dict):
            raise SpecError([("", "does not hold a mapping of spec fields")], base_source)
        parse_spec(base, base_source)
    except SpecError as exc:
        raise SpecError([(loc, line) for line in exc.lines()], source) from None
    return base


def _under(loc: str, base_source: str | None, inner: tuple[str | int, ...]) -> str:
    """A path inside a base: under `loc` for a mapping, or naming its file."""
    if base_source is None:
        return ".".join(filter(None, (loc, format_path(inner))))
    return f"{loc}: {base_source}: {format_path(inner)}"


def parse_study(data: Any, source: str | None = None, base_dir: str | Path | None = None, *,
                max_cases: int | None = None) -> Study:
    """Validate and expand already-parsed study data; `base_dir` resolves base paths.
    More than `max_cases` cases (when given) is a `TooManyCases`."""
    spec = validate_mapping(StudySpec, data, source, "study")
    base = None if spec.base is None else load_base(spec.base, base_dir, source, "base")
    loaded: dict[str, dict[str, Any]] = {}  # cases sharing a base file read it once
    case_bases = []
    for i, entry in enumerate(spec.cases):
        if entry.base is None:
            case_bases.append(copy.deepcopy(base))
        elif isinstance(entry.base, str):
            if entry.base not in loaded:
                loaded[entry.base] = load_base(entry.base, base_dir, source, f"cases.{i}.base")
            case_bases.append(copy.deepcopy(loaded[entry.base]))
        else:
            case_bases.append(load_base(entry.base, base_dir, source, f"cases.{i}.base"))
    return expand_study(spec, base, source, case_bases, max_cases=max_cases)


def load_study(path: str | Path, *, max_cases: int | None = None) -> Study:
    """Read, validate and expand a YAML study spec; a `SpecError` names every problem,
    a `TooManyCases` a study of more than `max_cases` cases (when given)."""
    source = str(path)
    text = read_text(path, "study")
    return parse_study(load_yaml(text, source), source, Path(path).parent,
                       max_cases=max_cases)

