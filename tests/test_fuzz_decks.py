"""Fuzz the SPHINX deck importer with mutations of the two decks in tests/data.

Every mutated deck, written as bytes and read by `import_file`, must either import to a
spec that validates (and reads back equal from the YAML `render_spec_yaml` writes, with
every warning named), or be refused with a `SpecError` whose every line has a line and
column; no other exception may escape, nothing may be written beside the deck, and no
example may take more than 2 s. The examples are tallied per deck, mutation and outcome
and printed when the module ends (`python -m pytest -q tests/test_fuzz_decks.py -s`).

The default run is derandomized and keeps no database, so CI sees the same examples
every time; the long variant (`-m long`, left out otherwise) runs 4,000.
"""

from __future__ import annotations

import re
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphstudy.io.sphinx import WARNINGS, import_file, render_spec_yaml
from sphstudy.spec import RunSpec, SpecError
from sphstudy.spec.loading import load_yaml, parse_spec

DATA = Path(__file__).resolve().parent / "data"
DECKS = {name: (DATA / f"{name}.sphinx").read_text(encoding="utf-8")
         for name in ("disconnect_factor", "layout_variants")}
MAX_SECONDS = 2.0

_TOKEN = re.compile(r"[;{}]|[^\s;{}]+")
_STATEMENT = re.compile(r"[^;{}]+;")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_LOCATED = re.compile(r"line \d+, column \d+")
_WARNING = re.compile(r"\[([a-z0-9-]+)\] line \d+: ")

WORDS = ["abc", "TRUE", "FALSE", "box", "al", "end_region", "x1", "yes", "0x1A", "1,5", "e5"]
NUMBERS = ["0", "1", "-1", "2.", "0.5", "1e5", "-3.e-2", "40", "3000", "1.5"]
HUGE = ["1e308", "1.7976931348623157e308", "1e400", "-1e999", "1e-400", "4.9e-324",
        "-0.", "9" * 400, "1" * 20000 + "x", "0." + "0" * 3000 + "1", "1e" + "9" * 30]
NAN_INF = ["nan", "NaN", "NAN", "-nan", "+nan", "nan(0x1)", "1.#QNAN", "inf", "-inf", "+Inf",
           "INF", "Infinity", "-infinity", "1.#INF", "∞", "-∞", "1e999999999"]
UNICODE = ["café", "名前", "α", "Ω1", "\u200b", "\u202e", "\ufeff", "𝟙", "١٢٣", "１２３", "½",
           "ﬁ", "e\u0301", "\u00a0", "\u2028", "\u3000", "ℌ", "😀", "\U0010ffff", "\ufffd"]
BYTES = [b"\x00", b"\xff", b"\xfe", b"\x01", b"\x07", b"\x1b", b"\x1c", b"\x7f", b"\x80",
         b"\xc3\x28", b"\xe2\x82", b"\xed\xa0\x80", b"\xf4\x90\x80\x80", b"\xc0\xaf",
         b"\xc2\x85", b"\xe2\x80\xa8", b"\xef\xbb\xbf", b"\r", b"\x0c", b"\x00" * 16]

#: (variant, deck, mutation, outcome) -> examples; printed by `teardown_module`.
TALLY: Counter[tuple[str, str, str, str]] = Counter()


# --- mutations: (draw, deck text) -> deck bytes -------------------------------


def _pick(draw: Callable, pattern: re.Pattern[str], text: str) -> re.Match[str] | None:
    matches = list(pattern.finditer(text))
    return draw(st.sampled_from(matches)) if matches else None


def _replace(text: str, match: re.Match[str] | None, new: str) -> str:
    if match is None:
        return text + new
    return text[:match.start()] + new + text[match.end():]


def _numbers(text: str) -> list[re.Match[str]]:
    return [m for m in _TOKEN.finditer(text) if _NUMBER.fullmatch(m.group())]


def delete_statement(draw: Callable, text: str) -> str:
    return _replace(text, _pick(draw, _STATEMENT, text), "")


def delete_token(draw: Callable, text: str) -> str:
    return _replace(text, _pick(draw, _TOKEN, text), "")


def duplicate_statement(draw: Callable, text: str) -> str:
    statement = _pick(draw, _STATEMENT, text)
    if statement is None:
        return text
    where = draw(st.sampled_from([statement.end(), *(m.end() for m in _STATEMENT.finditer(text))]))
    return text[:where] + " " + statement.group() + text[where:]


def retype_value(draw: Callable, text: str) -> str:
    token = _pick(draw, _TOKEN, text)
    if token is None:
        return text
    word = token.group()
    if _NUMBER.fullmatch(word):
        new = draw(st.sampled_from(WORDS))
    elif word.upper() in ("TRUE", "FALSE"):
        new = draw(st.sampled_from(["1", "0", "1.0", "-1", "2"]))
    else:
        new = draw(st.sampled_from(NUMBERS))
    return _replace(text, token, new)


def swap_tokens(draw: Callable, text: str) -> str:
    tokens = list(_TOKEN.finditer(text))
    if len(tokens) < 2:
        return text
    i, j = sorted(draw(st.lists(st.integers(0, len(tokens) - 1), min_size=2, max_size=2,
                                unique=True)))
    a, b = tokens[i], tokens[j]
    return (text[:a.start()] + b.group() + text[a.end():b.start()] + a.group()
            + text[b.end():])


def truncate(draw: Callable, text: str) -> str:
    return text[:draw(st.integers(0, len(text)))]


def deep_nesting(draw: Callable, text: str) -> str:
    depth = draw(st.integers(2, 3000))
    shape = draw(st.sampled_from(["braces around", "braces inside", "regions", "comments",
                                  "unclosed"]))
    if shape == "braces around":
        return "{" * depth + text + "}" * depth
    token = _pick(draw, _TOKEN, text)
    at = token.start() if token is not None else 0
    if shape == "braces inside":
        return text[:at] + "{ " * depth + "} " * depth + text[at:]
    if shape == "regions":
        opened = "".join(f"create_region r{k} {{ " for k in range(depth))
        closed = "} end_region; " * depth
        return text[:at] + opened + closed + text[at:]
    if shape == "comments":
        return text[:at] + "/* " * depth + "*/ " * depth + text[at:]
    return text[:at] + "{ " * depth + text[at:]


def huge_number(draw: Callable, text: str) -> str:
    numbers = _numbers(text)
    token = draw(st.sampled_from(numbers)) if numbers else None
    return _replace(text, token, draw(st.sampled_from(HUGE)))


def nan_inf(draw: Callable, text: str) -> str:
    numbers = _numbers(text)
    token = draw(st.sampled_from(numbers)) if numbers else None
    return _replace(text, token, draw(st.sampled_from(NAN_INF)))


def unicode(draw: Callable, text: str) -> str:
    token = _pick(draw, _TOKEN, text)
    new = draw(st.one_of(st.sampled_from(UNICODE),
                         st.text(st.characters(exclude_categories=("Cs",)), min_size=1,
                                 max_size=6)))
    if token is None:
        return new + text
    word = token.group()
    k = draw(st.integers(0, len(word)))
    return _replace(text, token, draw(st.sampled_from([new, word[:k] + new + word[k:]])))


def line_ends(draw: Callable, text: str) -> str:
    """Windows or old-Mac line ends, a byte-order mark, then one more mutation."""
    text = text.replace("\n", draw(st.sampled_from(["\r\n", "\r", "\n\r"])))
    text = draw(st.sampled_from(["", "\ufeff"])) + text
    return draw(st.sampled_from([delete_token, retype_value, truncate]))(draw, text)


#: Mutations of the deck's text; `insert_bytes` works on the bytes themselves.
TEXT_MUTATIONS: dict[str, Callable[[Callable, str], str]] = {
    "delete-statement": delete_statement,
    "delete-token": delete_token,
    "duplicate-statement": duplicate_statement,
    "retype-value": retype_value,
    "swap-tokens": swap_tokens,
    "truncate": truncate,
    "deep-nesting": deep_nesting,
    "huge-number": huge_number,
    "nan-inf": nan_inf,
    "unicode": unicode,
    "line-ends": line_ends,
}
MUTATIONS = [*TEXT_MUTATIONS, "insert-bytes"]


def insert_bytes(draw: Callable, text: str) -> bytes:
    data = text.encode("utf-8")
    for _ in range(draw(st.integers(1, 4))):
        chunk = draw(st.one_of(st.sampled_from(BYTES), st.binary(min_size=1, max_size=8)))
        at = draw(st.integers(0, len(data)))
        data = data[:at] + chunk + data[at:]
    return data


def mutate(draw: Callable, kind: str, text: str) -> bytes:
    if kind == "insert-bytes":
        return insert_bytes(draw, text)
    return TEXT_MUTATIONS[kind](draw, text).encode("utf-8")


# --- one example ------------------------------------------------------------


def _check_imported(spec: RunSpec, warnings: list[str]) -> None:
    assert isinstance(spec, RunSpec)
    for warning in warnings:
        name = _WARNING.match(warning)
        assert name is not None and name.group(1) in WARNINGS, warning
    text = render_spec_yaml(spec, warnings, "deck.sphinx", schema_path=None)
    assert parse_spec(load_yaml(text, "deck.yaml"), "deck.yaml") == spec


def _check_refused(error: SpecError, path: Path) -> None:
    assert error.source == str(path)
    lines = error.lines()
    assert lines and all(_LOCATED.search(line) for line in lines), lines


def check(variant: str, deck: str, kind: str, data: bytes, directory: Path) -> None:
    """Import `data` from a file in `directory`; check the outcome and tally it."""
    path = directory / "deck.sphinx"
    path.write_bytes(data)
    start = time.perf_counter()
    try:
        spec, warnings = import_file(path)
    except SpecError as error:
        elapsed = time.perf_counter() - start
        _check_refused(error, path)
        outcome = "refused"
    else:
        _check_imported(spec, warnings)
        elapsed = time.perf_counter() - start
        outcome = "imported"
    assert elapsed < MAX_SECONDS, f"{elapsed:.2f} s for one deck"
    assert [p.name for p in directory.iterdir()] == ["deck.sphinx"]
    TALLY[variant, deck, kind, outcome] += 1


def _example(variant: str, base: Path, deck: str, kind: str, draw: Callable) -> None:
    data = mutate(draw, kind, DECKS[deck])
    with tempfile.TemporaryDirectory(dir=base) as directory:
        check(variant, deck, kind, data, Path(directory))


_CASES = {"deck": st.sampled_from(sorted(DECKS)), "kind": st.sampled_from(MUTATIONS),
          "data": st.data()}
_SETTINGS = {"derandomize": True, "database": None, "deadline": None,
             "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large]}


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz_decks")


@settings(max_examples=300, **_SETTINGS)
@given(**_CASES)
def test_mutated_decks_import_or_are_refused_at_a_line(base, deck, kind, data):
    _example("ci", base, deck, kind, data.draw)


@pytest.mark.slow
@pytest.mark.long
@settings(max_examples=4000, **_SETTINGS)
@given(**_CASES)
def test_many_mutated_decks_import_or_are_refused_at_a_line(base, deck, kind, data):
    _example("slow", base, deck, kind, data.draw)


def test_unmutated_decks_import(tmp_path):
    for deck, text in DECKS.items():
        check("unmutated", deck, "none", text.encode("utf-8"), tmp_path)
        (tmp_path / "deck.sphinx").unlink()
    assert TALLY["unmutated", "layout_variants", "none", "imported"] == 1


def teardown_module() -> None:
    """Print the tally: examples per variant, deck and mutation, by outcome."""
    rows: dict[tuple[str, str, str], Counter[str]] = {}
    for (variant, deck, kind, outcome), count in sorted(TALLY.items()):
        rows.setdefault((variant, deck, kind), Counter())[outcome] += count
    print(f"\n{'variant':<9} {'deck':<18} {'mutation':<20} {'imported':>8} {'refused':>8}")
    totals: dict[tuple[str, str], Counter[str]] = {}
    for (variant, deck, kind), outcomes in rows.items():
        print(f"{variant:<9} {deck:<18} {kind:<20} {outcomes['imported']:>8} "
              f"{outcomes['refused']:>8}")
        totals.setdefault((variant, deck), Counter()).update(outcomes)
    for (variant, deck), outcomes in totals.items():
        print(f"{variant:<9} {deck:<18} {'(all)':<20} {outcomes['imported']:>8} "
              f"{outcomes['refused']:>8}")
