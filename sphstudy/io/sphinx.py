"""Import SPHINX input decks (the seed report's format) into run specs.

`import_deck(text)` reads a deck, validates what it means (`parse_spec`) and returns the
run-spec dict plus one named warning per statement that has no counterpart in a run spec
or for which the importer had to decide something; `import_file(path)` does the same for
a file and returns the `RunSpec`; `render_spec_yaml` writes what
`sphstudy import-sphinx DECK -o SPEC.yaml` gives a user.

Syntax read here: `/* block */` and `// line` comments; the whole deck may be
wrapped in `{ ... }`; statements are `keyword args... ;`; three kinds of block,
each closed by `}` and its own end statement::

    create_region NAME { stmts } end_region;
    strength_parameters MODEL NAME { stmts } end_strength;
    eos_parameters MODEL NAME { stmts } end_eos;

Statements may share a line and may run over several; a block may sit on one line.
Lines end in LF, CR LF or CR; a leading byte-order mark is dropped.
Booleans are `TRUE`/`FALSE` (any case); numbers are C/Fortran style (`200.0e-06`,
`5.24e5`, `0.`, `-3.`), in ASCII digits: `nan`, `inf` and literals beyond a double
(`1e400`) are errors. A deck is UTF-8 text: a byte that is not UTF-8 (`import_file`,
through `read_text`) or a control character other than tab, line feed, vertical tab,
form feed and carriage return is an error at its line and column.

Every error is a `SpecError` whose path is `line L, column C` (1-based). Errors come
in three stages, each reported only if the one before found nothing:

1. Syntax (an unterminated comment, a missing `;`, unbalanced braces, a block end
   that closes nothing or the wrong block): the first one stops the import.
2. The deck's own rules, all collected in deck order: an unknown keyword or one in
   the wrong block, a wrong argument count, a word that is not the number or boolean
   it must be, a keyword given twice, a region or parameter set defined twice, a
   transform of a region not created yet, a region's `eos_model` / `strength_model`
   that disagrees with its parameter set, `use_grid_gen FALSE`.
3. The run spec's validation of the mapping the deck means: its field checks and its
   whole-spec checks (material names, groups, coupling, dimension, output variables)
   are not repeated here. Each problem is reported at the deck token its field came
   from, its reason prefixed with the field path (`line 16, column 25:
   coupling.factors.0.groups.1: unknown group 'a2' ...`); a field the deck never sets
   (a missing `dimension`) is reported just past the deck's last token, naming the
   statement that sets it. No statement is silently dropped: what is not translated is
   an error or a named warning.

Each warning is `[NAME] line L: text`; `WARNINGS` maps every NAME to its meaning:

- `no-counterpart`: the keyword has no counterpart in a run spec (`NO_COUNTERPART`
  says why); the statement is ignored.
- `strength-off`: `strength FALSE`, so a region's `strength_material` /
  `strength_model` is ignored and the region is a fluid.
- `probe-variables-unused`: `probe_dump_variables` in a deck without probes; ignored.
- `damage-failure-from-pmin`: `disconnect_damage TRUE` names no failure model (a deck
  cannot); `coupling.failure: pmin` is chosen, the failure SPHINX's EOS cutoff implies
  (a particle whose pressure reaches its EOS's negative `pmin` is failed). Without an
  EOS with a negative `pmin` the statement is an error.
- `weighting-stress-only`: a disconnect factor outside [0, 1] runs under the spec's
  default `coupling.weighting: stress_only` (w on the stress force and its work only),
  not on every pair term as SPHINX is taken to do (`every_term`).

The translation rules a reader of a deck may not guess are in docs/choices.md ("SPHINX
decks"), the warnings and the test decks in docs/sphinx-import.md. The dict is built in
the spec's field order, with only the fields the deck sets (plus `units`), so that its
YAML reads like a hand-written spec.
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

from ..spec import RunSpec, SpecError
from ..spec.loading import SpecDumper, parse_spec, read_text, universal_newlines

__all__ = ["NO_COUNTERPART", "WARNINGS", "import_deck", "import_file", "render_spec_yaml"]

#: `history_dump_deltat` below this fraction of `max_time` means "every step" (0).
#: The reference deck asks for 1e-12 s in a 2e-4 s run (5e-9 of it); 1e-6 of the
#: run means a million records, more than the run has steps at any resolution here.
_EVERY_STEP_FRACTION = 1e-6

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

#: The name of every warning (`[NAME] line L: ...`) and what it means; see the docstring.
WARNINGS: dict[str, str] = {
    "no-counterpart": "the keyword has no counterpart in a run spec; the statement is ignored",
    "strength-off": "strength FALSE: the region's strength material is ignored (a fluid)",
    "probe-variables-unused": "probe_dump_variables in a deck without probes; ignored",
    "damage-failure-from-pmin": "disconnect_damage TRUE names no failure model: "
    "coupling.failure pmin is chosen, from the EOS pmin",
    "weighting-stress-only": "a disconnect factor outside [0, 1] runs under "
    "coupling.weighting stress_only, not on every pair term",
}

_REGION_KEYWORDS = ("density", "velocity", "type", "eos_material", "eos_model",
                    "strength_material", "strength_model")
#: A region's fields in the spec's order.
_REGION_FIELDS = ("shape", "density", "velocity", "eos", "strength", "transforms")
#: One way to match each literal: `[0-9]+\.?[0-9]*` split a run of digits in as many
#: ways as it is long, and took 9 s to refuse 20 000 digits followed by a letter.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
#: Control characters other than the whitespace C's isspace() knows (\t \n \v \f \r).
_CONTROL = re.compile(r"[\x00-\x08\x0e-\x1f\x7f-\x9f]")


def _no_counterpart_reason(keyword: str) -> str | None:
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

    control = _CONTROL.search(text)
    if control is not None:
        raise fail(control.start(), f"control character U+{ord(control.group()):04X}: a deck "
                   "is text (is this a binary file?)")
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


# --- the deck's own rules ----------------------------------------------------


class _Problem(Exception):
    def __init__(self, token: _Token, reason: str):
        super().__init__(reason)
        self.token = token
        self.reason = reason


@dataclass
class _Region:
    name: _Token
    fields: dict[str, Any] = field(default_factory=dict)  # the spec's region fields
    words: dict[str, _Token] = field(default_factory=dict)  # eos/strength material and model
    seen: dict[str, _Token] = field(default_factory=dict)


@dataclass
class _Material:
    name: _Token
    fields: dict[str, Any]  # `model` and the parameters, in deck order

    @property
    def model(self) -> str:
        return self.fields["model"]


def _count(stmt: _Statement | _Block, low: int, high: int | None = None) -> list[_Token]:
    """The arguments, if there are `low` (to `high`; -1: no upper bound) of them."""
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
                   f"({_USAGE.get(name, name)}), got {n}")


_USAGE = {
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
    "type": "type SHAPE KEY VALUE ..., or type box lower X Y [Z] upper X Y [Z]",
    "eos_material": "eos_material NAME",
    "eos_model": "eos_model MODEL",
    "strength_material": "strength_material NAME",
    "strength_model": "strength_model MODEL",
}


#: The statement that sets each top-level field a deck must set.
_SET_BY = {"dimension": "dimension", "materials": "eos_parameters", "regions": "create_region",
           "particles": "nparticles", "control": "max_time"}


def _number(token: _Token, what: str) -> float:
    if not _NUMBER.fullmatch(token.text):
        raise _Problem(token, f"{what}: expected a number, got {token.text!r}")
    value = float(token.text)
    if not math.isfinite(value):  # overflow: the literal does not fit a double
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


def _word(token: _Token, what: str) -> str:
    return token.text


def _geometry(token: _Token, what: str) -> str:
    """`cylindrical TRUE` is SPHINX's 2D axisymmetric (r-z) geometry, FALSE the Cartesian one."""
    return "axisymmetric" if _boolean(token, what) else "cartesian"


#: Single-valued top-level keywords that are one spec field each: (field path, reader).
_FIELDS: dict[str, tuple[str, Callable[[_Token, str], Any]]] = {
    "dimension": ("dimension", _integer),
    "cylindrical": ("geometry", _geometry),
    "disconnect_objects": ("coupling.disconnect_objects", _boolean),
    "disconnect_damage": ("coupling.disconnect_damage", _boolean),
    "nparticles": ("particles.nparticles", _integer),
    "h_inp": ("smoothing.h_inp", _number),
    "h_vary": ("smoothing.h_vary", _boolean),
    "average_nn": ("smoothing.average_nn", _integer),
    "density_method": ("density_method", _word),
    "max_time": ("control.max_time", _number),
    "max_steps": ("control.max_steps", _integer),
    "history_dump_deltat": ("output.history.interval", _number),
    "plot_dump_deltat": ("output.snapshots.interval", _number),
    "restart_dump_deltat": ("output.restart.interval", _number),
}

#: Every path `_Importer.spec` fills, in the spec's field order.
_ORDER = ("title", "units", "dimension", "geometry", "materials.eos",
          "materials.strength", "regions", "groups", "coupling.disconnect_objects",
          "coupling.factors", "coupling.disconnect_damage", "coupling.failure",
          "particles.nparticles", "smoothing.h_inp", "smoothing.h_vary",
          "smoothing.average_nn", "density_method",
          "control.max_time", "control.max_steps", "output.history.interval",
          "output.probes", "output.snapshots.interval", "output.snapshots.variables",
          "output.restart.interval")


def _put(data: dict[str, Any], path: str, value: Any) -> None:
    *parents, last = path.split(".")
    for key in parents:
        data = data.setdefault(key, {})
    data[last] = value


def _name(token: _Token, what: str) -> str:
    if not _IDENTIFIER.fullmatch(token.text):
        raise _Problem(token, f"{what}: {token.text!r} is not a valid name (letters, digits, "
                       "_ and -, starting with a letter)")
    return token.text


def _known(names: Any) -> str:
    names = list(names)
    return ", ".join(repr(n) for n in names) if names else "none defined"


def _in_deck_order(problems: list[tuple[_Token, str]]) -> list[tuple[str, str]]:
    ordered = sorted(problems, key=lambda p: (p[0].line, p[0].column))
    return [(token.at, reason) for token, reason in ordered]


class _Importer:
    """Statements to a run-spec dict, collecting the deck's problems and warnings.

    `where` maps spec field paths (`regions.cone.density`) to the deck token each came
    from, so that the spec's own problems can be reported in the deck.
    """

    def __init__(self) -> None:
        self.problems: list[tuple[_Token, str]] = []
        self.warnings: list[tuple[int, int, str]] = []
        self.where: dict[str, _Token] = {}
        self.seen: dict[str, _Token] = {}
        self.fields: dict[str, Any] = {}  # the `_FIELDS` keywords' values, by spec path
        self.titles: dict[str, str] = {}
        self.strength_off: _Token | None = None
        self.dump_variables: dict[str, _Token] = {}
        self.probe_variables: dict[str, _Token] = {}
        self.probe_variables_at: _Token | None = None
        self.probes: list[tuple[str, list[float]]] = []
        self.factors: list[dict[str, Any]] = []
        self.groups: dict[str, list[str]] = {}
        self.regions: dict[str, _Region] = {}
        self.materials: dict[str, dict[str, _Material]] = {"eos": {}, "strength": {}}
        self.top: dict[str, Callable[[Any], None]] = {
            **dict.fromkeys(_FIELDS, self.scalar),
            "problem_title": self.title, "run_title": self.title,
            "strength": self.strength_switch, "use_grid_gen": self.use_grid_gen,
            "disconnect_factor": self.disconnect_factor,
            "dump_variables": self.dump_vars, "probe_dump_variables": self.probe_vars,
            "lagrangian_probe": self.probe, "eulerian_probe": self.probe,
            "rotate_region": self.transform, "translate_region": self.transform,
            "group": self.group,
            "create_region": self.region,
            "strength_parameters": self.parameters, "eos_parameters": self.parameters,
        }

    # dispatch and bookkeeping

    def run(self, items: list[_Statement | _Block]) -> None:
        for item in items:
            self.guard(self.statement, item)

    def guard(self, handler: Callable[..., None], *args: Any) -> None:
        try:
            handler(*args)
        except _Problem as problem:
            self.problems.append((problem.token, problem.reason))

    def statement(self, stmt: _Statement | _Block) -> None:
        name = stmt.keyword.text
        handler = self.top.get(name)
        if handler is not None:
            handler(stmt)
            return
        reason = _no_counterpart_reason(name)
        if reason is not None:
            self.warn(stmt.keyword, "no-counterpart", f"{name}: no counterpart ({reason}); "
                      "ignored")
            return
        where = ""
        if name in _REGION_KEYWORDS:
            where = " at top level (it belongs inside a create_region block)"
        raise _Problem(stmt.keyword, f"unknown keyword {name!r}{where}")

    def warn(self, token: _Token, name: str, text: str) -> None:
        """Warning `name` (a key of `WARNINGS`) at `token`'s line."""
        self.warnings.append((token.line, token.column, f"[{name}] line {token.line}: {text}"))

    def once(self, stmt: _Statement | _Block, seen: dict[str, _Token] | None = None) -> None:
        seen = self.seen if seen is None else seen
        name = stmt.keyword.text
        if name in seen:
            raise _Problem(stmt.keyword, f"{name} given twice (first at line {seen[name].line})")
        seen[name] = stmt.keyword

    def mark(self, path: str, token: _Token) -> None:
        """Record `token` as where spec field `path` (and each parent not yet marked) came from."""
        while path and path not in self.where:
            self.where[path] = token
            path = path.rpartition(".")[0]

    def vector(self, path: str, at: _Token, tokens: list[_Token], what: str) -> list[float]:
        self.mark(path, at)
        for k, token in enumerate(tokens):
            self.mark(f"{path}.{k}", token)
        return [_number(token, what) for token in tokens]

    def collect(self, tokens: list[_Token], into: dict[str, _Token], path: str = "") -> None:
        """Names into `into`, each once, in deck order (SPHINX accumulates them)."""
        for token in tokens:
            if token.text not in into:
                if path:
                    self.mark(f"{path}.{len(into)}", token)
                into[token.text] = token

    # top-level keywords

    def scalar(self, stmt: _Statement) -> None:
        path, read = _FIELDS[stmt.keyword.text]
        (value,) = _count(stmt, 1)
        parsed = read(value, stmt.keyword.text)
        self.once(stmt)
        self.fields[path] = parsed
        self.mark(path, value)

    def title(self, stmt: _Statement) -> None:
        args = _count(stmt, 1, -1)
        self.once(stmt)
        self.titles[stmt.keyword.text] = " ".join(token.text for token in args)

    def strength_switch(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        on = _boolean(value, "strength")
        self.once(stmt)
        self.strength_off = None if on else stmt.keyword

    def use_grid_gen(self, stmt: _Statement) -> None:
        (value,) = _count(stmt, 1)
        if not _boolean(value, "use_grid_gen"):
            raise _Problem(value, "use_grid_gen FALSE cannot be honoured: the lattice "
                           "generator is the only way particles are made")
        self.once(stmt)

    def disconnect_factor(self, stmt: _Statement) -> None:
        factor, *groups = _count(stmt, 3)
        path = f"coupling.factors.{len(self.factors)}"
        value = _number(factor, "disconnect_factor")
        self.mark(path, stmt.keyword)
        self.mark(f"{path}.factor", factor)
        for k, group in enumerate(groups):
            self.mark(f"{path}.groups.{k}", group)
        self.factors.append({"groups": [group.text for group in groups], "factor": value})
        if not 0.0 <= value <= 1.0:
            self.warn(factor, "weighting-stress-only", f"disconnect_factor {factor.text} is "
                      "outside [0, 1]: it runs under coupling.weighting stress_only (w = "
                      f"{1.0 - value:g} on the stress force and its work only); set "
                      "weighting: every_term for w on every pair term, SPHINX's rule")

    def dump_vars(self, stmt: _Statement) -> None:
        self.collect(_count(stmt, 1, -1), self.dump_variables, "output.snapshots.variables")

    def probe_vars(self, stmt: _Statement) -> None:
        self.collect(_count(stmt, 1, -1), self.probe_variables)
        self.probe_variables_at = self.probe_variables_at or stmt.keyword

    def probe(self, stmt: _Statement) -> None:
        path = f"output.probes.{len(self.probes)}.position"
        position = self.vector(path, stmt.keyword, _count(stmt, 3), stmt.keyword.text)
        self.probes.append((stmt.keyword.text.removesuffix("_probe"), position))

    def transform(self, stmt: _Statement) -> None:
        region, *rest = _count(stmt, 4)
        if region.text not in self.regions:
            raise _Problem(region, f"{stmt.keyword.text}: unknown region {region.text!r} "
                           f"(regions created before this line: {_known(self.regions)})")
        steps = self.regions[region.text].fields.setdefault("transforms", [])
        step = "rotate" if stmt.keyword.text == "rotate_region" else "translate"
        path = f"regions.{region.text}.transforms.{len(steps)}.{step}"
        steps.append({step: self.vector(path, stmt.keyword, rest, stmt.keyword.text)})

    def group(self, stmt: _Statement) -> None:
        name, *members = _count(stmt, 2, -1)
        path = f"groups.{name.text}"
        self.mark(path, name)
        group = self.groups.setdefault(name.text, [])
        for member in members:
            self.mark(f"{path}.{len(group)}", member)
            group.append(member.text)

    # blocks

    def region(self, block: _Block) -> None:
        (name,) = _count(block, 1)
        if name.text in self.regions:
            raise _Problem(name, f"create_region: region {name.text!r} is created twice "
                           f"(first at line {self.regions[name.text].name.line})")
        region = _Region(name)
        self.regions[name.text] = region
        self.mark(f"regions.{name.text}", name)
        for stmt in block.body:
            self.guard(self.region_statement, region, stmt)

    def region_statement(self, region: _Region, stmt: _Statement) -> None:
        name = stmt.keyword.text
        if name not in _REGION_KEYWORDS:
            if name in self.top or _no_counterpart_reason(name) is not None:
                raise _Problem(stmt.keyword, f"{name} is not allowed inside a create_region "
                               "block")
            raise _Problem(stmt.keyword, f"unknown keyword {name!r} in a create_region block "
                           f"(known there: {', '.join(_REGION_KEYWORDS)})")
        self.once(stmt, region.seen)
        path = f"regions.{region.name.text}"
        if name == "type":
            region.fields["shape"] = self.shape(f"{path}.shape", stmt)
        elif name == "velocity":
            region.fields["velocity"] = self.vector(f"{path}.velocity", stmt.keyword,
                                                    _count(stmt, 3), "velocity")
        else:
            (value,) = _count(stmt, 1)
            region.words[name] = value
            if name == "density":
                region.fields["density"] = _number(value, "density")
                self.mark(f"{path}.density", value)
            elif name.endswith("_material"):
                key = name.removesuffix("_material")
                region.fields[key] = value.text
                self.mark(f"{path}.{key}", value)

    def shape(self, path: str, stmt: _Statement) -> dict[str, Any]:
        kind, *rest = _count(stmt, 1, -1)
        self.mark(path, kind)
        if kind.text == "box":
            return self.box(path, stmt, rest)
        if len(rest) % 2:
            raise _Problem(stmt.keyword, f"type {kind.text}: expected KEY VALUE pairs after "
                           f"the shape type ({_USAGE['type']}), got {len(rest)} words")
        shape: dict[str, Any] = {"type": kind.text}
        for key, value in zip(rest[::2], rest[1::2]):
            if key.text in shape:
                raise _Problem(key, f"type {kind.text}: {key.text} given twice")
            shape[key.text] = _number(value, f"type {kind.text} {key.text}")
            self.mark(f"{path}.{key.text}", value)
        return shape

    def box(self, path: str, stmt: _Statement, rest: list[_Token]) -> dict[str, Any]:
        usage = "type box lower X Y [Z] upper X Y [Z], or type box X0 Y0 X1 Y1"
        if rest and rest[0].text == "lower":
            uppers = [k for k, token in enumerate(rest) if token.text == "upper"]
            if len(uppers) != 1:
                raise _Problem(stmt.keyword, f"type box: expected one 'upper' ({usage})")
            u = uppers[0]
            corners = {"lower": (rest[0], rest[1:u]), "upper": (rest[u], rest[u + 1:])}
        else:
            if not rest or len(rest) % 2:
                raise _Problem(stmt.keyword, f"wrong number of arguments: a box corner to "
                               f"corner takes 2 x dimension numbers, got {len(rest)} ({usage})")
            half = len(rest) // 2
            corners = {"lower": (stmt.keyword, rest[:half]),
                       "upper": (stmt.keyword, rest[half:])}
        return {"type": "box", **{corner: self.vector(f"{path}.{corner}", at, tokens,
                                                      f"type box {corner}")
                                  for corner, (at, tokens) in corners.items()}}

    def parameters(self, block: _Block) -> None:
        kind = block.keyword.text.removesuffix("_parameters")
        table = self.materials[kind]
        model, name = _count(block, 2)
        _name(name, block.keyword.text)
        if name.text in table:
            raise _Problem(name, f"{block.keyword.text}: {name.text!r} is defined twice "
                           f"(first at line {table[name.text].name.line})")
        path = f"materials.{kind}.{name.text}"
        self.mark(path, name)
        self.mark(f"{path}.model", model)
        fields: dict[str, Any] = {"model": model.text}
        seen = {"model": model}

        def parameter(stmt: _Statement) -> None:
            self.once(stmt, seen)
            (value,) = _count(stmt, 1)
            fields[stmt.keyword.text] = _number(value, stmt.keyword.text)
            self.mark(f"{path}.{stmt.keyword.text}", value)

        for stmt in block.body:
            self.guard(parameter, stmt)
        table[name.text] = _Material(name, fields)

    # checks that need the whole deck

    def finish(self) -> None:
        for region in self.regions.values():
            for kind in ("eos", "strength"):
                self.guard(self.check_material, region, kind)
        for index in range(len(self.probes)):
            for k, token in enumerate(self.probe_variables.values()):
                self.mark(f"output.probes.{index}.variables.{k}", token)
        if self.probe_variables_at is not None and not self.probes:
            self.warn(self.probe_variables_at, "probe-variables-unused",
                      "probe_dump_variables: the deck has no probes; ignored")
        self.guard(self.failure_model)

    def failure_model(self) -> None:
        """`disconnect_damage TRUE` needs a failure model, which a deck cannot name:
        SPHINX's is its EOS cutoff, so the pmin model is chosen if an EOS has one."""
        if not self.fields.get("coupling.disconnect_damage"):
            return
        at = self.where["coupling.disconnect_damage"]
        cutoffs = [f"{name} {self.where[f'materials.eos.{name}.pmin'].text}"
                   for name, m in self.materials["eos"].items() if m.fields.get("pmin", 0.0) < 0]
        if not cutoffs:
            raise _Problem(at, "disconnect_damage TRUE: damage disconnects need a failure "
                           "model; a deck names none, and no eos_parameters set has the "
                           "negative pmin the pmin failure model fails particles at")
        self.fields["coupling.failure"] = "pmin"
        self.mark("coupling.failure", at)
        self.warn(at, "damage-failure-from-pmin", "disconnect_damage TRUE names no failure "
                  "model: coupling.failure is pmin (a particle whose pressure reaches its "
                  f"EOS's pmin is failed), from the pmin of eos {', '.join(cutoffs)}")

    def check_material(self, region: _Region, kind: str) -> None:
        """A region's `{kind}_model` against its parameter set; `strength FALSE` applied."""
        label = f"region {region.name.text}"
        material = region.words.get(f"{kind}_material")
        model = region.words.get(f"{kind}_model")
        if kind == "strength" and self.strength_off is not None:
            given = material or model
            if given is not None:
                keyword = "strength_material" if material else "strength_model"
                self.warn(given, "strength-off", f"{keyword}: ignored because strength is "
                          f"FALSE (line {self.strength_off.line}); {label} is a fluid")
            region.fields.pop("strength", None)
            return
        if model is None:
            return
        if material is None:
            raise _Problem(model, f"{label}: {kind}_model without {kind}_material")
        defined = self.materials[kind].get(material.text)  # an unknown one is the spec's to report
        if defined is not None and model.text != defined.model:
            raise _Problem(model, f"{label}: {kind}_model {model.text!r} disagrees with "
                           f"{kind}_parameters {material.text} (line {defined.name.line}), "
                           f"which is {defined.model!r}")

    # the spec dict, and the spec's problems in the deck

    def spec(self) -> dict[str, Any]:
        fields = dict(self.fields)
        if self.titles:
            fields["title"] = " ".join(self.titles[key] for key in ("problem_title", "run_title")
                                       if key in self.titles)
        fields["units"] = "cgs"
        for kind, table in self.materials.items():
            if table:
                fields[f"materials.{kind}"] = {name: m.fields for name, m in table.items()}
        if self.regions:
            fields["regions"] = {name: {key: r.fields[key] for key in _REGION_FIELDS
                                        if key in r.fields} for name, r in self.regions.items()}
        if self.groups:
            fields["groups"] = self.groups
        if self.factors:
            fields["coupling.factors"] = self.factors
        if fields.get("control.max_steps") == 0:  # SPHINX: no limit
            del fields["control.max_steps"]
        interval = fields.get("output.history.interval")
        if interval is not None and interval < _EVERY_STEP_FRACTION * fields.get(
                "control.max_time", 0.0):
            fields["output.history.interval"] = 0.0
        if self.probes:
            fields["output.probes"] = self.probe_list()
        if self.dump_variables:
            fields["output.snapshots.variables"] = list(self.dump_variables)
        data: dict[str, Any] = {}
        for path in _ORDER:
            if path in fields:
                _put(data, path, fields[path])
        return data

    def probe_list(self) -> list[dict[str, Any]]:
        counts: dict[str, int] = {}
        probes = []
        for kind, position in self.probes:
            counts[kind] = counts.get(kind, 0) + 1
            probes.append({"name": f"{kind}_{counts[kind]}", "kind": kind,
                           "position": position, "variables": list(self.probe_variables)})
        return probes

    def in_deck(self, error: SpecError, end: _Token) -> SpecError:
        """The spec's problems at the deck tokens their fields came from, in deck order;
        those at fields the deck never set at `end` (just past its last token), naming
        the statement that sets them."""
        placed = []
        for path, reason in error.problems:
            token = self.token_for(path)
            if token is None:
                keyword = _SET_BY.get(path.partition(".")[0])
                if keyword is not None:
                    reason = f"{reason} (the deck has no {_USAGE[keyword]})"
                token = end
            placed.append((token, f"{path}: {reason}"))
        return SpecError(_in_deck_order(placed), error.source)

    def token_for(self, path: str) -> _Token | None:
        """The token of the longest marked prefix of `path` (a field or one of its parents)."""
        while path:
            if path in self.where:
                return self.where[path]
            path = path.rpartition(".")[0]
        return None


def _keyword_test(importer: _Importer) -> Callable[[str, str], bool]:
    """Whether a word starts a statement in a context (to spot a missing ';')."""

    def is_keyword(word: str, context: str) -> bool:
        if context == "region":
            return word in _REGION_KEYWORDS
        if context == "parameters":  # `KEY NUMBER;` statements
            return not _NUMBER.fullmatch(word)
        return (word in importer.top or word in _END_OF
                or _no_counterpart_reason(word) is not None)

    return is_keyword


# --- public API ----------------------------------------------------------------


def _lines(text: str) -> str:
    """`text` without a leading byte-order mark and with CR LF and lone CR line ends as
    LF (Python's universal newlines), so that a deck saved on Windows or an old Mac has
    its `//` comments end, and its lines counted, where an editor shows them."""
    return universal_newlines(text.removeprefix("\ufeff"))


def _import(text: str, source: str) -> tuple[dict[str, Any], RunSpec, list[str]]:
    """(spec dict, validated RunSpec, warnings) of deck `text`; see the module docstring."""
    importer = _Importer()
    tokens = _tokens(_lines(text), source)
    items = _Parser(tokens, source, _keyword_test(importer)).deck()
    importer.run(items)
    importer.finish()
    if importer.problems:
        raise SpecError(_in_deck_order(importer.problems), source)
    data = importer.spec()
    try:
        spec = parse_spec(data, source)
    except SpecError as error:
        end = _Token("", *tokens[-1].after()) if tokens else _Token("", 1, 1)
        raise importer.in_deck(error, end) from None
    warnings = [text for _, _, text in sorted(importer.warnings, key=lambda w: (w[0], w[1]))]
    return data, spec, warnings


def import_deck(text: str, source: str = "<deck>") -> tuple[dict[str, Any], list[str]]:
    """Translate and validate SPHINX deck `text`: (the run-spec dict, warnings).

    Warnings (deck order) name each statement that has no counterpart in a run spec,
    or that was ignored, with its line. Raises `SpecError` (paths `line L, column C`,
    `source` as the file) for any error; see the module docstring.
    """
    data, _, warnings = _import(text, source)
    return data, warnings


def import_file(path: str | Path) -> tuple[RunSpec, list[str]]:
    """Read the deck at `path`, translate and validate it: (RunSpec, warnings).

    Every failure is a `SpecError` whose source is `path`: a file `read_text` cannot
    read (missing, not a regular file, too large, bytes that are not UTF-8), a deck
    error, an invalid spec.
    """
    source = str(path)
    _, spec, warnings = _import(read_text(path, "deck"), source)
    return spec, warnings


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
