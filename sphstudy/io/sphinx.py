"""Import SPHINX input decks (the seed report's format) into run specs.

`import_deck(text)` reads a deck and returns the run-spec dict it means, plus
one warning per statement that has no counterpart in a run spec;
`import_file(path)` also validates it (`parse_spec`); `render_spec_yaml` writes
what `sphstudy import-sphinx DECK -o SPEC.yaml` gives a user.

Syntax read here: `/* block */` and `// line` comments; the whole deck may be
wrapped in `{ ... }`; statements are `keyword args... ;`; three kinds of block,
each closed by `}` and its own end statement::

    create_region NAME { stmts } end_region;
    strength_parameters MODEL NAME { stmts } end_strength;
    eos_parameters MODEL NAME { stmts } end_eos;

Booleans are `TRUE`/`FALSE` (any case); numbers are C/Fortran style (`200.0e-06`,
`5.24e5`, `0.`, `-3.`).

Every error is a `SpecError` whose path is `line L, column C` (1-based) and whose
reason says what is wrong. Syntax errors (an unterminated comment, a missing `;`,
unbalanced braces, a block end that closes nothing or the wrong block, a value
that is not a number or boolean where one is needed, a wrong argument count) stop
at the first one. Semantic errors (an unknown keyword, region, group, material or
model; a model that disagrees with the parameters it names; a keyword given twice;
a value that cannot be honoured, such as `cylindrical TRUE`) are all collected and
reported together, in deck order. No statement is silently dropped: what is not
translated is an error, or a warning if it is in `NO_COUNTERPART`.

Translation rules a reader of the deck may not guess:

- `title` is `problem_title` and `run_title` joined by a space; `units` is always
  `cgs` (SPHINX decks are CGS).
- `history_dump_deltat T` with T below `EVERY_STEP_FRACTION * max_time` means
  "every step" (the reference deck writes `1e-12` for that) and becomes
  `output.history.interval: 0`. This is a faithful translation, so it gives no
  warning.
- `max_steps 0` means no limit: `control.max_steps` is left out.
- `cylindrical FALSE` and `use_grid_gen TRUE` say what a run spec always means and
  are dropped silently; `TRUE` / `FALSE` respectively cannot be honoured (errors).
- `strength FALSE` makes every region a fluid: their `strength_material` (and
  `strength_model`) are ignored with a warning each; the strength parameter sets
  are still imported into `materials.strength`. A deck without `strength` keeps
  the strength materials its regions name.
- Probes are named `lagrangian_1`, `lagrangian_2`, ... and `eulerian_1`, ... in
  deck order; `probe_dump_variables` (all of them together) applies to every
  probe.
- `type box` takes `lower x y [z] upper x y [z]`, or `2 * dimension` numbers
  corner to corner.
- Vectors (`velocity`, `rotate_region`, `translate_region`, probe points) take
  exactly three numbers, as SPHINX writes them.
- Single-valued keywords given twice are errors (as a key given twice in a YAML
  spec is); `dump_variables`, `probe_dump_variables`, `group`, probes,
  `disconnect_factor` and the region transforms accumulate in deck order.
- A region's `eos_model` / `strength_model` only check the model of the named
  parameter set (which may come later in the deck); they add nothing to the spec.

The dict is built in the spec's field order, with only the fields the deck sets
(plus `units`), so that its YAML reads like a hand-written spec.
"""

from __future__ import annotations

import bisect
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..spec import VARIABLES, RunSpec, SpecError
from ..spec.loading import SpecDumper, parse_spec, read_text

__all__ = [
    "EVERY_STEP_FRACTION",
    "NO_COUNTERPART",
    "import_deck",
    "import_file",
    "no_counterpart_reason",
    "render_spec_yaml",
]

#: `history_dump_deltat` below this fraction of `max_time` means "every step" (0).
#: The reference deck asks for 1e-12 s in a 2e-4 s run (5e-9 of it); 1e-6 of the
#: run means a million records, more than the run has steps at any resolution here.
EVERY_STEP_FRACTION = 1e-6

_GRAPHICS = "graphics are not part of a run spec"
_FORMAT = "output formats are fixed by sphstudy (netCDF and YAML)"
_UNDEFINED = "its meaning is not defined by the report, so it is not guessed"

#: Deck keywords with no counterpart in a run spec, and why: each gives one warning.
#: A trailing `*` matches every keyword with that prefix.
NO_COUNTERPART: dict[str, str] = {
    "graphics": _GRAPHICS,
    "plot_xminmax": "plot windows are not part of a run spec",
    "plot_yminmax": "plot windows are not part of a run spec",
    "color_plot_variable": _GRAPHICS,
    "plot_reflected_particles": _GRAPHICS,
    "particle_plot_cycle_frequency": _GRAPHICS,
    "dump_reflected_particles": "snapshots hold the real particles only (no reflected "
    "boundary particles are made)",
    "step_print_delta": "console progress is not part of a run spec",
    "restart_dump_format": _FORMAT,
    "restart_dump_type": _FORMAT,
    "plot_dump_format": _FORMAT,
    "plot_dump_type": _FORMAT,
    "history_dump_type": _FORMAT,
    "debug_*": "SPHINX debugging switches are not part of a run spec",
    "heff_fsteps": _UNDEFINED,
    "nparticle_mult": _UNDEFINED,
}

#: Parameter keywords of each material model: name -> required (else optional).
_EOS_MODELS: dict[str, dict[str, bool]] = {
    "linear_us_up": {"c0": True, "s": True, "gamma0": True, "gamma1": False,
                     "solid_density": True, "pmin": False},
}
_STRENGTH_MODELS: dict[str, dict[str, bool]] = {
    "elastic_perfectly_plastic": {"shear_modulus": True, "yield": True},
}

_REGION_KEYWORDS = ("density", "velocity", "type", "eos_material", "eos_model",
                    "strength_material", "strength_model")
_SHAPES = ("cylinder", "cone", "sphere", "box")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")


def no_counterpart_reason(keyword: str) -> str | None:
    """Why `keyword` has no counterpart in a run spec, or None if it is not in the table."""
    if keyword in NO_COUNTERPART:
        return NO_COUNTERPART[keyword]
    for pattern, reason in NO_COUNTERPART.items():
        if pattern.endswith("*") and keyword.startswith(pattern[:-1]):
            return reason
    return None


# --- tokens ------------------------------------------------------------------


@dataclass(frozen=True)
class _Token:
    text: str
    line: int
    column: int

    @property
    def kind(self) -> str:
        return self.text if self.text in (";", "{", "}") else "word"

    @property
    def at(self) -> str:
        return f"line {self.line}, column {self.column}"

    def after(self) -> tuple[int, int]:
        """(line, column) just past this token: where a missing `;` belongs."""
        return self.line, self.column + len(self.text)


def _tokens(text: str, source: str) -> list[_Token]:
    line_starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def token(start: int, end: int) -> _Token:
        line = bisect.bisect_right(line_starts, start)
        return _Token(text[start:end], line, start - line_starts[line - 1] + 1)

    def fail(start: int, reason: str) -> SpecError:
        return SpecError([(token(start, start).at, reason)], source)

    out: list[_Token] = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c.isspace():
            i += 1
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            if end < 0:
                raise fail(i, "unterminated comment: '/*' has no closing '*/'")
            i = end + 2
        elif text.startswith("//", i):
            end = text.find("\n", i)
            i = n if end < 0 else end
        elif text.startswith("*/", i):
            raise fail(i, "'*/' without an opening '/*'")
        elif c in ";{}":
            out.append(token(i, i + 1))
            i += 1
        else:
            j = i
            while (j < n and not text[j].isspace() and text[j] not in ";{}"
                   and not text.startswith(("/*", "//", "*/"), j)):
                j += 1
            out.append(token(i, j))
            i = j
    return out


# --- syntax: statements and blocks -------------------------------------------


@dataclass
class _Statement:
    keyword: _Token
    args: list[_Token]


@dataclass
class _Block:
    keyword: _Token
    args: list[_Token]
    body: list[_Statement]


@dataclass(frozen=True)
class _BlockKind:
    end: str
    context: str


_BLOCKS = {
    "create_region": _BlockKind("end_region", "region"),
    "strength_parameters": _BlockKind("end_strength", "parameters"),
    "eos_parameters": _BlockKind("end_eos", "parameters"),
}
_END_OF = {kind.end: opener for opener, kind in _BLOCKS.items()}


class _Parser:
    """Tokens to statements and blocks; raises SpecError at the first syntax error."""

    def __init__(self, tokens: list[_Token], source: str, keywords: Callable[[str, str], bool]):
        self.tokens = tokens
        self.pos = 0
        self.source = source
        self.is_keyword = keywords

    def fail(self, where: _Token | tuple[int, int], reason: str) -> SpecError:
        if isinstance(where, tuple):
            line, column = where
            return SpecError([(f"line {line}, column {column}", reason)], self.source)
        return SpecError([(where.at, reason)], self.source)

    def peek(self) -> _Token | None:
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def take(self) -> _Token:
        token = self.tokens[self.pos]
        self.pos += 1
        return token

    def deck(self) -> list[_Statement | _Block]:
        outer = None
        first = self.peek()
        if first is not None and first.kind == "{":
            outer = self.take()
        items = self.items(outer, "top")
        if outer is not None:
            self.take()  # the closing '}', which items() stopped at
            extra = self.peek()
            if extra is not None:
                raise self.fail(extra, f"{extra.text!r} after the '}}' that closes the deck")
        return items

    def items(self, opened: _Token | None, context: str) -> list[_Statement | _Block]:
        """Statements up to the '}' closing `opened` (not taken), or the end of the deck."""
        items: list[_Statement | _Block] = []
        while True:
            token = self.peek()
            if token is None:
                if opened is not None:
                    raise self.fail(opened, "unbalanced braces: this '{' is never closed "
                                    "(the deck ends first)")
                return items
            if token.kind == "}":
                if opened is not None:
                    return items
                raise self.fail(token, "unbalanced braces: '}' without a matching '{'")
            if token.kind == "{":
                raise self.fail(token, "unexpected '{': a block opens only after "
                                "create_region NAME, strength_parameters MODEL NAME or "
                                "eos_parameters MODEL NAME")
            if token.kind == ";":  # an empty statement
                self.take()
                continue
            items.append(self.statement(context))

    def statement(self, context: str) -> _Statement | _Block:
        keyword = self.take()
        name = keyword.text
        if name in _END_OF:
            where = "" if context == "top" else ", before the '}' that closes this block"
            raise self.fail(keyword, f"unknown block end: {name} without a matching "
                            f"{_END_OF[name]} block{where}")
        if name in _BLOCKS and context != "top":
            raise self.fail(keyword, f"{name} cannot be nested inside another block")
        args: list[_Token] = []
        last = keyword
        while True:
            token = self.peek()
            if token is None or token.kind == "}":
                raise self.missing_semicolon(last, name)
            if token.kind == ";":
                self.take()
                if name in _BLOCKS:
                    raise self.fail(keyword, f"{name} needs a '{{ ... }}' block")
                return _Statement(keyword, args)
            if token.kind == "{":
                if name in _BLOCKS:
                    return self.block(keyword, args)
                raise self.fail(token, f"unexpected '{{' in the {name} statement "
                                "(missing ';'?)")
            if token.line != last.line and self.is_keyword(token.text, context):
                raise self.missing_semicolon(last, name)
            args.append(self.take())
            last = token

    def block(self, keyword: _Token, args: list[_Token]) -> _Block:
        kind = _BLOCKS[keyword.text]
        opened = self.take()
        body = self.items(opened, kind.context)
        close = self.take()
        end = self.peek()
        if end is None or end.text != kind.end:
            if end is not None and end.text in _END_OF:
                raise self.fail(end, f"unknown block end: {end.text} does not close a "
                                f"{keyword.text} block (expected {kind.end})")
            raise self.fail(end or close, f"expected '{kind.end};' after the '}}' of the "
                            f"{keyword.text} block opened at line {keyword.line}")
        self.take()
        semicolon = self.peek()
        if semicolon is None or semicolon.kind != ";":
            raise self.missing_semicolon(end, kind.end)
        self.take()
        return _Block(keyword, args, body)  # type: ignore[arg-type]

    def missing_semicolon(self, last: _Token, name: str) -> SpecError:
        return self.fail(last.after(), f"missing ';' at the end of the {name} statement")


# --- semantics ---------------------------------------------------------------


class _Problem(Exception):
    def __init__(self, token: _Token, reason: str):
        super().__init__(reason)
        self.token = token
        self.reason = reason


@dataclass
class _Region:
    name: _Token
    shape: dict[str, Any] | None = None
    box_corners: tuple[_Token, list[float]] | None = None  # corner-to-corner form
    density: float | None = None
    velocity: list[float] | None = None
    eos: _Token | None = None
    eos_model: _Token | None = None
    strength: _Token | None = None
    strength_model: _Token | None = None
    transforms: list[dict[str, list[float]]] = field(default_factory=list)
    seen: dict[str, _Token] = field(default_factory=dict)


@dataclass
class _Material:
    model: str
    name: _Token
    params: dict[str, float]


def _usage(keyword: str) -> str:
    return _TOP_USAGE.get(keyword, keyword)


_TOP_USAGE = {
    "problem_title": "problem_title TEXT",
    "run_title": "run_title TEXT",
    "density_method": "density_method continuity|sum_mW",
    "disconnect_objects": "disconnect_objects TRUE|FALSE",
    "disconnect_factor": "disconnect_factor F GROUP_A GROUP_B",
    "disconnect_damage": "disconnect_damage TRUE|FALSE",
    "restart_dump_deltat": "restart_dump_deltat T",
    "plot_dump_deltat": "plot_dump_deltat T",
    "dump_variables": "dump_variables NAME...",
    "history_dump_deltat": "history_dump_deltat T",
    "max_steps": "max_steps N",
    "max_time": "max_time T",
    "dimension": "dimension D",
    "cylindrical": "cylindrical TRUE|FALSE",
    "use_grid_gen": "use_grid_gen TRUE|FALSE",
    "h_vary": "h_vary TRUE|FALSE",
    "h_inp": "h_inp H",
    "average_nn": "average_nn N",
    "lagrangian_probe": "lagrangian_probe X Y Z",
    "eulerian_probe": "eulerian_probe X Y Z",
    "probe_dump_variables": "probe_dump_variables NAME...",
    "nparticles": "nparticles N",
    "strength": "strength TRUE|FALSE",
    "rotate_region": "rotate_region REGION AX AY AZ",
    "translate_region": "translate_region REGION DX DY DZ",
    "group": "group NAME REGION...",
    "create_region": "create_region NAME { ... } end_region;",
    "strength_parameters": "strength_parameters MODEL NAME { ... } end_strength;",
    "eos_parameters": "eos_parameters MODEL NAME { ... } end_eos;",
    "density": "density RHO",
    "velocity": "velocity VX VY VZ",
    "type": "type SHAPE ...",
    "eos_material": "eos_material NAME",
    "eos_model": "eos_model MODEL",
    "strength_material": "strength_material NAME",
    "strength_model": "strength_model MODEL",
}


def _count(stmt: _Statement | _Block, low: int, high: int | None = None) -> list[_Token]:
    """The arguments, if there are `low` (to `high`; None: no upper bound) of them."""
    high = low if high is None else high
    n = len(stmt.args)
    if low <= n and (high < 0 or n <= high):
        return stmt.args
    name = stmt.keyword.text
    if high < 0:
        wanted = f"at least {low}"
    elif low == high:
        wanted = str(low)
    else:
        wanted = f"{low} to {high}"
    noun = "argument" if wanted in ("1", "at least 1") else "arguments"
    raise _Problem(stmt.keyword, f"wrong number of arguments: {name} takes {wanted} {noun} "
                   f"({_usage(name)}), got {n}")


def _number(token: _Token, what: str) -> float:
    if not _NUMBER.fullmatch(token.text):
        raise _Problem(token, f"{what}: expected a number, got {token.text!r}")
    value = float(token.text)
    if not math.isfinite(value):
        raise _Problem(token, f"{what}: {token.text} is out of range")
    return value


def _integer(token: _Token, what: str) -> int:
    value = _number(token, what)
    if value != int(value):
        raise _Problem(token, f"{what}: expected an integer, got {token.text}")
    return int(value)


def _boolean(token: _Token, what: str) -> bool:
    text = token.text.upper()
    if text not in ("TRUE", "FALSE"):
        raise _Problem(token, f"{what}: expected TRUE or FALSE, got {token.text!r}")
    return text == "TRUE"


def _name(token: _Token, what: str) -> str:
    if not _IDENTIFIER.fullmatch(token.text):
        raise _Problem(token, f"{what}: {token.text!r} is not a valid name (letters, digits, "
                       "_ and -, starting with a letter)")
    return token.text


def _variables(tokens: list[_Token], what: str, into: list[str]) -> None:
    for token in tokens:
        if token.text not in VARIABLES:
            raise _Problem(token, f"{what}: unknown variable {token.text!r} "
                           f"(known: {', '.join(VARIABLES)})")
        if token.text not in into:
            into.append(token.text)


def _vector(tokens: list[_Token], what: str) -> list[float]:
    return [_number(token, what) for token in tokens]


def _known(names: Any) -> str:
    names = list(names)
    return ", ".join(repr(n) for n in names) if names else "none defined"


class _Importer:
    """Statements to a run-spec dict, collecting semantic problems and warnings."""

    def __init__(self, source: str):
        self.source = source
        self.problems: list[tuple[_Token, str]] = []
        self.warnings: list[tuple[int, int, str]] = []
        self.seen: dict[str, _Token] = {}
        self.values: dict[str, Any] = {}  # single-valued top-level keywords
        self.dump_variables: list[str] = []
        self.probe_variables: list[str] = []
        self.probe_variables_at: _Token | None = None
        self.probes: list[tuple[_Token, str, list[float]]] = []
        self.factors: list[tuple[_Token, float, _Token, _Token]] = []
        self.groups: dict[str, list[tuple[_Token, _Token]]] = {}  # name -> (name, region)
        self.regions: dict[str, _Region] = {}
        self.eos: dict[str, _Material] = {}
        self.strength: dict[str, _Material] = {}
        self.top: dict[str, Callable[[Any], None]] = {
            "problem_title": self.title, "run_title": self.title,
            "density_method": self.density_method,
            "disconnect_objects": self.flag, "disconnect_damage": self.flag,
            "disconnect_factor": self.disconnect_factor,
            "restart_dump_deltat": self.number, "plot_dump_deltat": self.number,
            "history_dump_deltat": self.number, "max_time": self.number,
            "h_inp": self.number,
            "dump_variables": self.dump_vars, "probe_dump_variables": self.probe_vars,
            "max_steps": self.integer, "dimension": self.integer,
            "average_nn": self.integer, "nparticles": self.integer,
            "cylindrical": self.cylindrical, "use_grid_gen": self.use_grid_gen,
            "h_vary": self.flag, "strength": self.flag,
            "lagrangian_probe": self.probe, "eulerian_probe": self.probe,
            "rotate_region": self.transform, "translate_region": self.transform,
            "group": self.group,
            "create_region": self.region,
            "strength_parameters": self.parameters, "eos_parameters": self.parameters,
        }

    # dispatch

    def run(self, items: list[_Statement | _Block]) -> None:
        for item in items:
            self.guard(self.statement, item)

    def guard(self, handler: Callable[[Any], None], item: Any) -> None:
        try:
            handler(item)
        except _Problem as problem:
            self.problems.append((problem.token, problem.reason))

    def statement(self, stmt: _Statement | _Block) -> None:
        name = stmt.keyword.text
        handler = self.top.get(name)
        if handler is not None:
            handler(stmt)
            return
        reason = no_counterpart_reason(name)
        if reason is not None:
            self.warn(stmt.keyword, f"{name}: no counterpart ({reason}); ignored")
            return
        where = ""
        if name in _REGION_KEYWORDS:
            where = " at top level (it belongs inside a create_region block)"
        raise _Problem(stmt.keyword, f"unknown keyword {name!r}{where}")

    def warn(self, token: _Token, text: str) -> None:
        self.warnings.append((token.line, token.column, f"line {token.line}: {text}"))

    def once(self, stmt: _Statement | _Block, seen: dict[str, _Token] | None = None) -> None:
        seen = self.seen if seen is None else seen
        name = stmt.keyword.text
        if name in seen:
            raise _Problem(stmt.keyword, f"{name} given twice (first at line {seen[name].line})")
        seen[name] = stmt.keyword

    # top-level keywords

    def title(self, stmt: _Statement) -> None:
        args = _count(stmt, 1, -1)
        self.once(stmt)
        self.values[stmt.keyword.text] = " ".join(token.text for token in args)

    def density_method(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        if value.text not in ("continuity", "sum_mW"):
            raise _Problem(value, f"density_method: expected continuity or sum_mW, "
                           f"got {value.text!r}")
        self.once(stmt)
        self.values["density_method"] = value.text

    def flag(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        flag = _boolean(value, stmt.keyword.text)
        self.once(stmt)
        self.values[stmt.keyword.text] = (flag, stmt.keyword)

    def number(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        number = _number(value, stmt.keyword.text)
        self.once(stmt)
        self.values[stmt.keyword.text] = number

    def integer(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        number = _integer(value, stmt.keyword.text)
        if stmt.keyword.text == "max_steps" and number < 0:
            raise _Problem(value, "max_steps: must be 0 (no limit) or positive")
        self.once(stmt)
        self.values[stmt.keyword.text] = number

    def cylindrical(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        if _boolean(value, "cylindrical"):
            raise _Problem(value, "cylindrical TRUE cannot be honoured: 2D axisymmetric runs "
                           "are not supported")
        self.once(stmt)

    def use_grid_gen(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        if not _boolean(value, "use_grid_gen"):
            raise _Problem(value, "use_grid_gen FALSE cannot be honoured: the lattice "
                           "generator is the only way particles are made")
        self.once(stmt)

    def disconnect_factor(self, stmt: _Statement) -> None:
        factor, first, second = _count(stmt, 3)
        value = _number(factor, "disconnect_factor")
        _name(first, "disconnect_factor")
        _name(second, "disconnect_factor")
        if first.text == second.text:
            raise _Problem(second, f"disconnect_factor: the two groups must differ "
                           f"(got {first.text!r} twice)")
        pair = {first.text, second.text}
        for earlier, _, a, b in self.factors:
            if {a.text, b.text} == pair:
                raise _Problem(stmt.keyword, f"disconnect_factor: groups {sorted(pair)} "
                               f"already have a factor (line {earlier.line})")
        self.factors.append((stmt.keyword, value, first, second))

    def dump_vars(self, stmt: _Statement) -> None:
        _variables(_count(stmt, 1, -1), "dump_variables", self.dump_variables)

    def probe_vars(self, stmt: _Statement) -> None:
        _variables(_count(stmt, 1, -1), "probe_dump_variables", self.probe_variables)
        self.probe_variables_at = self.probe_variables_at or stmt.keyword

    def probe(self, stmt: _Statement) -> None:
        position = _vector(_count(stmt, 3), stmt.keyword.text)
        kind = stmt.keyword.text.removesuffix("_probe")
        self.probes.append((stmt.keyword, kind, position))

    def transform(self, stmt: _Statement) -> None:
        region, *rest = _count(stmt, 4)
        vector = _vector(rest, stmt.keyword.text)
        if region.text not in self.regions:
            raise _Problem(region, f"{stmt.keyword.text}: unknown region {region.text!r} "
                           f"(regions created before this line: {_known(self.regions)})")
        step = "rotate" if stmt.keyword.text == "rotate_region" else "translate"
        self.regions[region.text].transforms.append({step: vector})

    def group(self, stmt: _Statement) -> None:
        name, *members = _count(stmt, 2, -1)
        _name(name, "group")
        self.groups.setdefault(name.text, []).extend((name, member) for member in members)

    # blocks

    def region(self, block: _Block) -> None:
        (name,) = _count(block, 1)
        _name(name, "create_region")
        if name.text in self.regions:
            raise _Problem(name, f"create_region: region {name.text!r} is created twice "
                           f"(first at line {self.regions[name.text].name.line})")
        region = _Region(name)
        self.regions[name.text] = region
        for stmt in block.body:
            self.guard(lambda s: self.region_statement(region, s), stmt)
        for keyword, what in (("type", "shape"), ("density", "density"),
                              ("eos_material", "eos")):
            if keyword not in region.seen:
                self.problems.append((name, f"region {name.text!r} has no {keyword} "
                                      f"(its {what} is required)"))

    def region_statement(self, region: _Region, stmt: _Statement) -> None:
        name = stmt.keyword.text
        if name not in _REGION_KEYWORDS:
            if name in self.top or no_counterpart_reason(name) is not None:
                raise _Problem(stmt.keyword, f"{name} is not allowed inside a create_region "
                               "block")
            raise _Problem(stmt.keyword, f"unknown keyword {name!r} in a create_region block "
                           f"(known there: {', '.join(_REGION_KEYWORDS)})")
        # Marked as given first, so that a bad value is not also reported as missing.
        self.once(stmt, region.seen)
        if name == "density":
            (value,) = _count(stmt, 1)
            region.density = _number(value, "density")
        elif name == "velocity":
            region.velocity = _vector(_count(stmt, 3), "velocity")
        elif name == "type":
            region.shape = self.shape(region, stmt)
        else:
            (value,) = _count(stmt, 1)
            if name.endswith("_material"):
                _name(value, name)
            setattr(region, name.removesuffix("_material"), value)

    def shape(self, region: _Region, stmt: _Statement) -> dict[str, Any]:
        args = _count(stmt, 1, -1)
        kind, rest = args[0], args[1:]
        if kind.text not in _SHAPES:
            raise _Problem(kind, f"unknown region type {kind.text!r} "
                           f"(known: {', '.join(_SHAPES)})")
        if kind.text == "box":
            return self.box(region, stmt, rest)
        wanted = ("radius",) if kind.text == "sphere" else ("radius", "length")
        usage = "type " + kind.text + "".join(f" {w} {w[0].upper()}" for w in wanted)
        if len(rest) != 2 * len(wanted):
            raise _Problem(stmt.keyword, f"wrong number of arguments: {usage}, got "
                           f"{len(args)} arguments")
        shape: dict[str, Any] = {"type": kind.text}
        values: dict[str, float] = {}
        for key, value in zip(rest[::2], rest[1::2]):
            if key.text not in wanted:
                raise _Problem(key, f"type {kind.text}: expected {' and '.join(wanted)}, "
                               f"got {key.text!r} ({usage})")
            if key.text in values:
                raise _Problem(key, f"type {kind.text}: {key.text} given twice")
            values[key.text] = _number(value, f"type {kind.text} {key.text}")
        shape.update((key, values[key]) for key in wanted)
        return shape

    def box(self, region: _Region, stmt: _Statement, rest: list[_Token]) -> dict[str, Any]:
        usage = "type box lower X Y [Z] upper X Y [Z], or type box X0 Y0 X1 Y1"
        if rest and rest[0].text == "lower":
            uppers = [k for k, token in enumerate(rest) if token.text == "upper"]
            if len(uppers) != 1:
                raise _Problem(stmt.keyword, f"type box: expected one 'upper' ({usage})")
            lower, upper = rest[1:uppers[0]], rest[uppers[0] + 1:]
            if not (1 <= len(lower) <= 3 and len(upper) == len(lower)):
                raise _Problem(stmt.keyword, f"wrong number of arguments: lower and upper "
                               f"need the same number (1 to 3) of numbers, got {len(lower)} "
                               f"and {len(upper)} ({usage})")
            return {"type": "box", "lower": _vector(lower, "type box lower"),
                    "upper": _vector(upper, "type box upper")}
        if len(rest) not in (2, 4, 6):
            raise _Problem(stmt.keyword, f"wrong number of arguments: a box corner to corner "
                           f"takes 2 x dimension numbers, got {len(rest)} ({usage})")
        numbers = _vector(rest, "type box")
        half = len(numbers) // 2
        region.box_corners = (stmt.keyword, numbers)
        return {"type": "box", "lower": numbers[:half], "upper": numbers[half:]}

    def parameters(self, block: _Block) -> None:
        kind = block.keyword.text
        models, table, noun = ((_EOS_MODELS, self.eos, "EOS") if kind == "eos_parameters"
                               else (_STRENGTH_MODELS, self.strength, "strength"))
        model, name = _count(block, 2)
        if model.text not in models:
            raise _Problem(model, f"{kind}: unknown {noun} model {model.text!r} "
                           f"(known: {', '.join(models)})")
        _name(name, kind)
        if name.text in table:
            raise _Problem(name, f"{kind}: {name.text!r} is defined twice (first at line "
                           f"{table[name.text].name.line})")
        wanted = models[model.text]
        params: dict[str, float] = {}
        seen: dict[str, _Token] = {}

        def parameter(stmt: _Statement) -> None:
            key = stmt.keyword.text
            if key not in wanted:
                raise _Problem(stmt.keyword, f"unknown keyword {key!r} for {noun} model "
                               f"{model.text} (known: {', '.join(wanted)})")
            self.once(stmt, seen)
            (value,) = _count(stmt, 1)
            params[key] = _number(value, key)

        for stmt in block.body:
            self.guard(parameter, stmt)
        missing = [key for key, required in wanted.items() if required and key not in seen]
        if missing:
            self.problems.append((name, f"{kind} {name.text}: missing {', '.join(missing)}"))
        table[name.text] = _Material(model.text, name, params)

    # checks that need the whole deck

    def finish(self) -> None:
        strength_on = self.values.get("strength", (True, None))
        for region in self.regions.values():
            self.guard(lambda r: self.check_materials(r, strength_on), region)
            if region.box_corners is not None and "dimension" in self.values:
                token, numbers = region.box_corners
                d = self.values["dimension"]
                if len(numbers) != 2 * d:
                    self.problems.append((token, f"type box: corner to corner takes "
                                          f"2 x dimension = {2 * d} numbers in {d}D, got "
                                          f"{len(numbers)}"))
        owner: dict[str, str] = {}
        for group, members in self.groups.items():
            for name, member in members:
                if member.text not in self.regions:
                    self.problems.append((member, f"group {group}: unknown region "
                                          f"{member.text!r} (regions: {_known(self.regions)})"))
                elif owner.get(member.text) == group:
                    self.problems.append((member, f"group {group}: region {member.text!r} "
                                          "is listed twice"))
                elif member.text in owner:
                    self.problems.append((member, f"group {group}: region {member.text!r} is "
                                          f"already in group {owner[member.text]!r} (a region "
                                          "may be in one group at most)"))
                else:
                    owner[member.text] = group
        disconnect, _ = self.values.get("disconnect_objects", (False, None))
        for keyword, _, first, second in self.factors:
            if not disconnect:
                self.problems.append((keyword, "disconnect_factor needs disconnect_objects "
                                      "TRUE (without it no factor is applied)"))
            for token in (first, second):
                if token.text not in self.groups:
                    self.problems.append((token, f"disconnect_factor: unknown group "
                                          f"{token.text!r} (groups: {_known(self.groups)})"))
        if self.probes and not self.probe_variables:
            self.problems.append((self.probes[0][0], f"{self.probes[0][0].text}: no "
                                  "probe_dump_variables in the deck, so the probe records "
                                  "nothing"))
        if self.probe_variables_at is not None and not self.probes:
            self.warn(self.probe_variables_at, "probe_dump_variables: the deck has no probes; "
                      "ignored")

    def check_materials(self, region: _Region, strength_on: tuple[bool, _Token | None]) -> None:
        label = f"region {region.name.text}"
        if region.eos is not None:
            self.check_model(label, region.eos, region.eos_model, self.eos, "eos")
        elif region.eos_model is not None:
            raise _Problem(region.eos_model, f"{label}: eos_model without eos_material")
        on, switch = strength_on
        if not on:
            given = region.strength or region.strength_model
            if given is not None:
                keyword = "strength_material" if region.strength else "strength_model"
                self.warn(given, f"{keyword}: ignored because strength is FALSE (line "
                          f"{switch.line}); region {region.name.text} is a fluid")
            region.strength = None
            return
        if region.strength is not None:
            self.check_model(label, region.strength, region.strength_model, self.strength,
                             "strength")
        elif region.strength_model is not None:
            raise _Problem(region.strength_model,
                           f"{label}: strength_model without strength_material")

    def check_model(self, label: str, material: _Token, model: _Token | None,
                    table: dict[str, _Material], kind: str) -> None:
        if material.text not in table:
            raise _Problem(material, f"{label}: {kind}_material {material.text!r} has no "
                           f"{kind}_parameters in the deck (defined: {_known(table)})")
        defined = table[material.text]
        if model is not None and model.text != defined.model:
            raise _Problem(model, f"{label}: {kind}_model {model.text!r} disagrees with "
                           f"{kind}_parameters {material.text} (line {defined.name.line}), "
                           f"which is {defined.model!r}")

    # the spec dict, in the spec's field order

    def spec(self) -> dict[str, Any]:
        v = self.values
        data: dict[str, Any] = {}
        titles = [v[key] for key in ("problem_title", "run_title") if key in v]
        if titles:
            data["title"] = " ".join(titles)
        data["units"] = "cgs"
        if "dimension" in v:
            data["dimension"] = v["dimension"]
        materials: dict[str, Any] = {}
        if self.eos:
            materials["eos"] = {name: {"model": m.model, **_ordered(m.params, _EOS_MODELS[m.model])}
                                for name, m in self.eos.items()}
        if self.strength:
            materials["strength"] = {
                name: {"model": m.model, **_ordered(m.params, _STRENGTH_MODELS[m.model])}
                for name, m in self.strength.items()
            }
        if materials:
            data["materials"] = materials
        if self.regions:
            data["regions"] = {name: _region_dict(region) for name, region in self.regions.items()}
        if self.groups:
            data["groups"] = {name: [member.text for _, member in members]
                              for name, members in self.groups.items()}
        coupling: dict[str, Any] = {}
        if "disconnect_objects" in v:
            coupling["disconnect_objects"] = v["disconnect_objects"][0]
        if self.factors:
            coupling["factors"] = [{"groups": [a.text, b.text], "factor": f}
                                   for _, f, a, b in self.factors]
        if "disconnect_damage" in v:
            coupling["disconnect_damage"] = v["disconnect_damage"][0]
        if coupling:
            data["coupling"] = coupling
        if "nparticles" in v:
            data["particles"] = {"nparticles": v["nparticles"]}
        smoothing = {}
        if "h_inp" in v:
            smoothing["h_inp"] = v["h_inp"]
        if "h_vary" in v:
            smoothing["h_vary"] = v["h_vary"][0]
        if "average_nn" in v:
            smoothing["average_nn"] = v["average_nn"]
        if smoothing:
            data["smoothing"] = smoothing
        if "density_method" in v:
            data["density_method"] = v["density_method"]
        control: dict[str, Any] = {}
        if "max_time" in v:
            control["max_time"] = v["max_time"]
        if v.get("max_steps"):
            control["max_steps"] = v["max_steps"]
        if control:
            data["control"] = control
        output = self.output()
        if output:
            data["output"] = output
        return data

    def output(self) -> dict[str, Any]:
        v = self.values
        output: dict[str, Any] = {}
        if "history_dump_deltat" in v:
            interval = v["history_dump_deltat"]
            if "max_time" in v and interval < EVERY_STEP_FRACTION * v["max_time"]:
                interval = 0.0
            output["history"] = {"interval": interval}
        if self.probes:
            counts: dict[str, int] = {}
            probes = []
            for _, kind, position in self.probes:
                counts[kind] = counts.get(kind, 0) + 1
                probes.append({"name": f"{kind}_{counts[kind]}", "kind": kind,
                               "position": position, "variables": list(self.probe_variables)})
            output["probes"] = probes
        snapshots: dict[str, Any] = {}
        if "plot_dump_deltat" in v:
            snapshots["interval"] = v["plot_dump_deltat"]
        if self.dump_variables:
            snapshots["variables"] = list(self.dump_variables)
        if snapshots:
            output["snapshots"] = snapshots
        if "restart_dump_deltat" in v:
            output["restart"] = {"interval": v["restart_dump_deltat"]}
        return output


def _ordered(params: dict[str, float], order: dict[str, bool]) -> dict[str, float]:
    return {key: params[key] for key in order if key in params}


def _region_dict(region: _Region) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if region.shape is not None:
        out["shape"] = region.shape
    if region.density is not None:
        out["density"] = region.density
    if region.velocity is not None:
        out["velocity"] = region.velocity
    if region.eos is not None:
        out["eos"] = region.eos.text
    if region.strength is not None:
        out["strength"] = region.strength.text
    if region.transforms:
        out["transforms"] = region.transforms
    return out


def _keyword_test(importer: _Importer) -> Callable[[str, str], bool]:
    """Whether a word starts a statement in a context (to spot a missing ';')."""
    parameters = {key for table in (_EOS_MODELS, _STRENGTH_MODELS)
                  for params in table.values() for key in params}

    def is_keyword(word: str, context: str) -> bool:
        if context == "region":
            return word in _REGION_KEYWORDS
        if context == "parameters":
            return word in parameters
        return (word in importer.top or word in _END_OF
                or no_counterpart_reason(word) is not None)

    return is_keyword


# --- public API ----------------------------------------------------------------


def import_deck(text: str, source: str = "<deck>") -> tuple[dict[str, Any], list[str]]:
    """Translate SPHINX deck `text` into (a run-spec dict for `parse_spec`, warnings).

    Warnings (deck order) name each statement that has no counterpart in a run spec,
    or that was ignored, with its line. Raises `SpecError` (paths `line L, column C`,
    `source` as the file) for any syntax or semantic error; see the module docstring.
    """
    importer = _Importer(source)
    items = _Parser(_tokens(text, source), source, _keyword_test(importer)).deck()
    importer.run(items)
    importer.finish()
    if importer.problems:
        ordered = sorted(importer.problems, key=lambda p: (p[0].line, p[0].column))
        raise SpecError([(token.at, reason) for token, reason in ordered], source)
    warnings = [text for _, _, text in sorted(importer.warnings, key=lambda w: (w[0], w[1]))]
    return importer.spec(), warnings


def import_file(path: str | Path) -> tuple[RunSpec, list[str]]:
    """Read the deck at `path`, translate and validate it: (RunSpec, warnings).

    Every failure (unreadable file, deck error, invalid spec) is a `SpecError` whose
    source is `path`.
    """
    source = str(path)
    text = read_text(path, "deck")
    data, warnings = import_deck(text, source)
    return parse_spec(data, source), warnings


def render_spec_yaml(
    spec: dict[str, Any] | RunSpec,
    warnings: list[str],
    deck_name: str,
    schema_path: str | None = "schemas/run_spec.schema.json",
) -> str:
    """The YAML file `sphstudy import-sphinx DECK -o SPEC.yaml` writes.

    `spec` is the dict `import_deck` returned (dumped as it is: only the fields the
    deck sets, in the spec's field order) or a validated `RunSpec` (dumped with the
    fields that were set, so the two give the same text). The header is the
    `yaml-language-server` schema line (left out when `schema_path` is None; give it
    relative to where the file is written), where the spec came from, and each
    warning as a comment. `load_spec` reads the result back to an equal RunSpec.
    """
    if isinstance(spec, RunSpec):
        data = spec.model_dump(mode="json", by_alias=True, exclude_unset=True)
    else:
        data = spec
    lines = []
    if schema_path is not None:
        lines.append(f"# yaml-language-server: $schema={_one_line(schema_path)}")
    lines.append(f"# Imported from the SPHINX deck {_one_line(deck_name)} "
                 "by `sphstudy import-sphinx`.")
    if warnings:
        lines.append(f"# Not carried over ({len(warnings)}):")
        lines.extend(f"#   {_one_line(warning)}" for warning in warnings)
    else:
        lines.append("# Every statement of the deck was carried over.")
    body = yaml.dump(data, Dumper=_DeckDumper, sort_keys=False, allow_unicode=True,
                     default_flow_style=None, width=100)
    return "\n".join(lines) + "\n" + body


def _one_line(text: str) -> str:
    return " ".join(str(text).splitlines())


class _DeckDumper(SpecDumper):
    """`SpecDumper` writing large and small floats as a deck does (`2.65e11`, `5e-7`)."""


def _represent_float(dumper: yaml.SafeDumper, value: float) -> yaml.Node:
    magnitude = abs(value)
    if not math.isfinite(value) or magnitude == 0 or 1e-3 <= magnitude < 1e5:
        return SpecDumper.represent_float(dumper, value)
    for digits in range(17):  # the shortest mantissa that reads back to the same float
        mantissa, exponent = f"{value:.{digits}e}".split("e")
        if float(f"{mantissa}e{exponent}") == value:
            break
    # `SpecLoader` reads `2.65e11` and `5e-7` as floats (YAML 1.2 style).
    return dumper.represent_scalar("tag:yaml.org,2002:float", f"{mantissa}e{int(exponent)}")


_DeckDumper.add_representer(float, _represent_float)
