"""The spec boundary under fuzzing (issue 13): every mutation of a YAML file in ``studies/``
is judged, in under 2 s, as a valid spec or a `SpecError` naming the file; no other
exception escapes and nothing is written.

Each example takes one file of ``studies/`` (a run, study or fit spec, told apart by its
top-level keys) and mutates it once: as parsed data dumped back to YAML (a key deleted
or renamed, a value retyped, swapped, made huge, NaN, unicode, a file path, or a raw
YAML snippet: deep nesting, an alias bomb, a tag, a huge literal) or as bytes (cut,
bytes inserted or deleted, a line repeated, line endings changed, deep block nesting
appended). The mutant is written beside the original in a copy of ``studies/``, so that
relative bases resolve, and judged by its loader, as ``sphstudy validate`` would.

The default run has 300 examples, derandomized so that CI is reproducible; the long
tier (``-m long``, left out otherwise) 5,000 new ones at random. ``pytest -s`` prints the count of examples per kind,
mutation and outcome; the last run's is also in the pytest cache (``sphstudy/fuzz_tally``).
"""

from __future__ import annotations

import copy
import json
import math
import shutil
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from sphstudy.fit import load_fit
from sphstudy.runner import geometry, scene
from sphstudy.spec import MAX_PARTICLES, SpecError, load_spec
from sphstudy.spec.loading import SpecDumper, SpecLoader, file_kind
from sphstudy.study import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"
#: Longest time one input may take to be judged.
BUDGET_S = 2.0
#: The case limit studies are loaded with. The CLI's is larger (10,000, or none with
#: --yes); validating a case takes 1 to 3 ms, so a study of that many legitimately takes
#: longer than the budget, while refusing one takes the same time at any count.
FUZZ_MAX_CASES = 500
#: Largest lattice `build_scene` is asked to fill (about 0.1 s). Bigger valid specs are
#: not built: 10^6 particles legitimately take longer than the budget. A spacing that
#: gives more than MAX_PARTICLES is built, since the scene must refuse it at once.
SCENE_POINTS = 200_000

# No example database (nothing written into the repository); the 2 s budget is checked
# by the test itself, since hypothesis's deadline would count the first call's imports.
# No explain phase: it traces every line while shrinking, which makes times meaningless.
_PHASES = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink]
CI = settings(derandomize=True, database=None, deadline=None, phases=_PHASES,
              suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(derandomize=False, database=None, deadline=None, phases=_PHASES,
                suppress_health_check=[HealthCheck.too_slow])
#: Examples of each kind in the fast tier (run specs are many and cheap).
CI_EXAMPLES = {"run": 140, "study": 100, "fit": 60}
SLOW_EXAMPLES = {"run": 2500, "study": 1500, "fit": 1000}


def _originals() -> dict[str, dict[str, tuple[bytes, Any]]]:
    """kind -> relative path -> (bytes, parsed data) of every YAML file in studies/."""
    out: dict[str, dict[str, tuple[bytes, Any]]] = {"run": {}, "study": {}, "fit": {}}
    for path in sorted(STUDIES.rglob("*.yaml")):
        raw = path.read_bytes()
        data = yaml.load(raw.decode("utf-8"), Loader=SpecLoader)
        out[file_kind(data)][path.relative_to(STUDIES).as_posix()] = (raw, data)
    return out


ORIGINALS = _originals()
KINDS = list(ORIGINALS)

# --- values a mutation puts in -----------------------------------------------------

UNICODE = [
    "\u202eevil", "مرحبا", "שלום", "🔥💥", "e\u0301\u0302", "\u200d\u200b", "\ufeff", "\ud800",
    "\udfff", "\x00", "\x85", "\u2028", "²", "١٢", "𝟙", "ǅ", "\u212a", "ı", "A" * 10_000,
]
HUGE = [1e308, -1e308, 1.7976931348623157e308, 10**400, -(10**400), 10**308, 2**63,
        2**63 - 1, -(2**63) - 1, 2**64, 5e-324, -5e-324, 1e-300, 2.2250738585072014e-308,
        0, -0.0, 10**12, 1e12]
NAN_INF = [math.nan, math.inf, -math.inf]
PATHS = ["", ".", "..", "/", "/dev/null", "/dev/zero", "/dev/stdin", "/dev/urandom",
         "/proc/self/pagemap", "/proc/self/mem", "/etc/passwd", "../../../../../../etc/hostname",
         "seed_scene.yaml\x00", "\ud800.yaml", "a" * 5000, "seed_scene.yaml/", "../studies",
         "seed_scene.yaml", "../seed_scene.yaml", "stability/pairing.yaml",
         "weld_calibration.yaml", "disconnect_factor.yaml", "planar_al_al.yaml"]


def _bomb(levels: int) -> str:
    items = ["&b0 [x, x, x, x, x, x, x, x, x, x]"]
    items += [f"&b{i} [{', '.join([f'*b{i - 1}'] * 10)}]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def _alias_chain(length: int) -> str:
    return "[&c0 [1], " + ", ".join(f"&c{i} [*c{i - 1}]" for i in range(1, length)) + "]"


RAW = [
    *("[" * d + "1" + "]" * d for d in (10, 63, 64, 65, 5000, 100_000)),
    *("{a: " * d + "1" + "}" * d for d in (10, 64, 65, 5000)),
    _bomb(2), _bomb(5), _bomb(9), _alias_chain(70), _alias_chain(1000), "&s [*s]", "*nope",
    "!!binary aGVsbG8=", "!!set {a: null, b: null}", "!!timestamp 2020-01-01", "2020-01-01",
    "2024-13-45", "!!python/object/apply:os.system [echo]", "!!omap [{a: 1}, {b: 2}]",
    "!!pairs [{a: 1}]", "!custom x", "!!float abc", "!!int 0xZZ", "!!str 1", "!!bool maybe",
    "!!map [1]", "1" + "0" * 5000, "-" + "9" * 4400, "1e99999", "0x" + "f" * 2000,
    "0b" + "1" * 20_000, "1:" * 3000 + "1", ".nan", "-.inf", "~", "''", "[]", "{}",
]
SPECIAL_BYTES = [
    b"\x00", b"\xff", b"\xfe\xff", b"\xef\xbb\xbf", b"\x1b[31m", b"\x07", b"\x7f", b"\x85",
    b"\xc2\x85", b"\xe2\x80\xa8", b"\xc0\x80", b"\xed\xa0\x80", b"\xf4\x90\x80\x80", b"\x80",
    b"\t", b"\r", b"\r\n", b"\x0c", b"\xe2\x80\xae", b"%YAML 1.2\n---\n", b"---\n", b"...\n",
    b"&a ", b"*a ", b"!!binary ", b"? ", b"{", b"[", b"'", b'"', b"#", b"|", b">", b"<<: ",
    b":", b"- ", b"\\",
]
PLACEHOLDER = "zzfuzzplaceholderzz"

TEXT = st.text(st.characters(exclude_categories=()), max_size=30)
RETYPED = st.one_of(
    TEXT, st.integers(), st.floats(), st.none(), st.booleans(),
    st.lists(st.one_of(st.integers(), st.floats(), TEXT), max_size=4),
    st.dictionaries(TEXT, st.integers(), max_size=3),
)

# --- mutations -------------------------------------------------------------------


def _paths(data: Any) -> list[tuple[Any, ...]]:
    """Every location in `data` (mapping keys and list indexes), outermost first."""
    out, stack = [], [((), data)]
    while stack:
        loc, node = stack.pop()
        items = node.items() if isinstance(node, dict) else (
            enumerate(node) if isinstance(node, list) else ())
        for key, child in items:
            out.append((*loc, key))
            stack.append(((*loc, key), child))
    return sorted(out, key=lambda loc: (len(loc), repr(loc)))


#: Names a key may be renamed to: every key of the originals (a field in the wrong place,
#: or given twice), a few fields none of them has, and YAML's merge key.
KEYS = sorted({str(loc[-1]) for files in ORIGINALS.values() for _, data in files.values()
               for loc in _paths(data) if isinstance(loc[-1], str)}
              | {"file", "linspace", "logspace", "zip", "verification", "<<"})


def _at(tree: Any, loc: tuple[Any, ...]) -> Any:
    for part in loc:
        tree = tree[part]
    return tree


def _parent(tree: Any, loc: tuple[Any, ...]) -> Any:
    return _at(tree, loc[:-1])


def _replace(draw: Any, tree: Any, value: Any) -> None:
    loc = draw(st.sampled_from(_paths(tree)))
    _parent(tree, loc)[loc[-1]] = value


def _delete(draw: Any, tree: Any) -> None:
    loc = draw(st.sampled_from(_paths(tree)))
    del _parent(tree, loc)[loc[-1]]


def _rename_key(draw: Any, tree: Any) -> None:
    keys = [loc for loc in _paths(tree) if isinstance(_parent(tree, loc), dict)]
    loc = draw(st.sampled_from(keys))
    parent = _parent(tree, loc)
    new = draw(st.one_of(st.sampled_from(KEYS), st.sampled_from(UNICODE), TEXT))
    items = [((new if key == loc[-1] else key), value) for key, value in parent.items()]
    parent.clear()
    parent.update(items)


def _swap(draw: Any, tree: Any) -> None:
    paths = _paths(tree)
    a = draw(st.sampled_from(paths))
    others = [b for b in paths if a[:len(b)] != b and b[:len(a)] != a]
    if others:
        b = draw(st.sampled_from(others))
        pa, pb = _parent(tree, a), _parent(tree, b)
        pa[a[-1]], pb[b[-1]] = pb[b[-1]], pa[a[-1]]


def _grow_axis(draw: Any, tree: Any) -> None:
    """An axis (a mapping with a `field`) made a range of many values: just over the
    fuzz's case limit, over MAX_CASES, 10^12 or 10^300 (with no axis: one added)."""
    num = draw(st.sampled_from([FUZZ_MAX_CASES + 1, 10**6 + 1, 10**12, 10**300, 2]))
    source = draw(st.sampled_from(["linspace", "logspace"]))
    values = {"start": draw(st.sampled_from([1e-300, 1, 0])),
              "stop": draw(st.sampled_from([2, 1e300, 1e308])), "num": num}
    axes = [loc for loc in _paths(tree) if isinstance(_at(tree, loc), dict)
            and "field" in _at(tree, loc)]
    if not axes:
        tree["axes"] = [{"field": "control.max_time", source: values}]
        return
    axis = _at(tree, draw(st.sampled_from(axes)))
    for key in ("values", "linspace", "logspace"):
        axis.pop(key, None)
    axis[source] = values


DATA_MUTATIONS = {
    "grow_axis": _grow_axis,
    "delete": _delete,
    "rename_key": _rename_key,
    "swap": _swap,
    "retype": lambda draw, tree: _replace(draw, tree, draw(RETYPED)),
    "huge_number": lambda draw, tree: _replace(draw, tree, draw(st.sampled_from(HUGE))),
    "nan_inf": lambda draw, tree: _replace(draw, tree, draw(st.sampled_from(NAN_INF))),
    "unicode": lambda draw, tree: _replace(draw, tree, draw(st.sampled_from(UNICODE))),
    "file_path": lambda draw, tree: _replace(draw, tree, draw(st.sampled_from(PATHS))),
    "raw_yaml": lambda draw, tree: _replace(draw, tree, PLACEHOLDER),
}


def _dump(tree: Any, draw: Any) -> bytes:
    text = yaml.dump(tree, Dumper=SpecDumper, sort_keys=False, allow_unicode=True,
                     default_flow_style=None)
    if PLACEHOLDER in text:
        text = text.replace(PLACEHOLDER, draw(st.sampled_from(RAW)), 1)
    return text.encode("utf-8", "surrogatepass")  # a lone surrogate: not UTF-8


def _deep_block(depth: int, sequence: bool) -> bytes:
    if sequence:  # `- - - 1`: one line
        return b"zz:\n " + b"- " * depth + b"1\n"
    levels = b"".join(b" " * (i + 1) + b"a:\n" for i in range(depth))  # one space a level
    return b"zz:\n" + levels + b" " * (depth + 1) + b"1\n"


def _mutate_bytes(draw: Any, raw: bytes) -> tuple[str, bytes]:
    name = draw(st.sampled_from(["truncate", "insert_bytes", "delete_bytes", "flip_byte",
                                 "duplicate_line", "line_endings", "deep_block"]))
    at = draw(st.integers(0, len(raw)))
    if name == "truncate":
        return name, raw[:at]
    if name == "insert_bytes":
        chunk = draw(st.one_of(st.sampled_from(SPECIAL_BYTES), st.binary(min_size=1, max_size=8)))
        return name, raw[:at] + chunk + raw[at:]
    if name == "delete_bytes":
        return name, raw[:at] + raw[at + draw(st.integers(1, 60)):]
    if name == "flip_byte":
        return name, raw[:at] + bytes([draw(st.integers(0, 255))]) + raw[at + 1:]
    if name == "duplicate_line":
        lines = raw.splitlines(keepends=True)
        k = draw(st.integers(0, len(lines) - 1))
        return name, b"".join([*lines[:k + 1], lines[k], *lines[k + 1:]])
    if name == "line_endings":
        ending = draw(st.sampled_from([b"\r\n", b"\r", b"\x85", b"\n\n"]))
        return name, draw(st.sampled_from([b"", b"\xef\xbb\xbf"])) + raw.replace(b"\n", ending)
    depth = draw(st.sampled_from([10, 64, 65, 300, 5000]))
    sequence = depth > 300 or draw(st.booleans())
    return name, raw.rstrip(b"\n") + b"\n" + _deep_block(depth, sequence)


def _mutant(draw: Any, kind: str) -> tuple[str, str, bytes]:
    """(original's relative path, mutation name, mutant bytes)."""
    rel = draw(st.sampled_from(sorted(ORIGINALS[kind])))
    raw, data = ORIGINALS[kind][rel]
    if draw(st.booleans()):
        return (rel, *_mutate_bytes(draw, raw))
    name = draw(st.sampled_from(sorted(DATA_MUTATIONS)))
    tree = copy.deepcopy(data)
    DATA_MUTATIONS[name](draw, tree)
    return rel, name, _dump(tree, draw)

# --- judging ---------------------------------------------------------------------


def _scene_size(spec: Any) -> tuple[float, float]:
    """(particles, lattice points) `build_scene` would make, estimated as it works: the
    regions' measure and the bounding box of them all, over the spacing^dimension; inf
    where a size overflows."""
    dim = spec.dimension
    placed = [scene._placed(r) for r in spec.regions.values()]
    filled = [p for p in placed if p.shape.kind != geometry.LAYER]
    with np.errstate(all="ignore"):
        try:
            total = np.float64(sum(geometry.measure(p.shape, dim) for p in filled))
        except OverflowError:  # a Python float's power
            return math.inf, math.inf
        spacing = np.float64(spec.particles.spacing or (total / spec.particles.nparticles)
                             ** (1 / dim))
        lo = np.min([geometry.bounds(p, dim)[0] for p in filled], axis=0)
        hi = np.max([geometry.bounds(p, dim)[1] for p in filled], axis=0)
        particles = math.exp(min(math.log(total) - dim * math.log(spacing), 700.0))
        return particles, float(np.prod((hi - lo) / spacing + 3))


def _judge_scene(spec: Any) -> str:
    """Build the scene of a valid run spec as `sphstudy validate` does, where that is
    cheap (see SCENE_POINTS); the outcome's name. A spec that would make more particles
    or lattice points than MAX_PARTICLES, or sizes a double cannot hold, must be refused
    by a SpecError at once."""
    particles, points = _scene_size(spec)
    if not (particles <= MAX_PARTICLES and points <= MAX_PARTICLES):  # NaN and inf too
        with pytest.raises(SpecError):
            scene.build_scene(spec)
        return "valid, scene refused: too large"
    if points > SCENE_POINTS:
        return "valid, scene not built (lattice too large to build within 2 s)"
    try:
        scene.build_scene(spec)
    except SpecError as exc:
        assert exc.lines()
        return "valid, scene refused"
    return "valid, scene built"


def _judge(kind: str, path: Path) -> str:
    """Load `path` as a `kind` of spec; the outcome's name (a SpecError propagates)."""
    if kind == "run":
        return _judge_scene(load_spec(path))
    if kind == "study":
        study = load_study(path, max_cases=FUZZ_MAX_CASES)
        for case in study.cases:  # workers and datasets get these as JSON
            json.dumps(case.data)
            json.dumps(case.values)
        return "valid"
    load_fit(path)
    return "valid"


def _snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")}


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of studies/ (mutants are written beside their originals), each original
    judged valid once (which also imports what loading needs)."""
    root = tmp_path_factory.mktemp("fuzz") / "studies"
    shutil.copytree(STUDIES, root)
    for kind, files in ORIGINALS.items():
        for rel in files:
            assert _judge(kind, root / rel).startswith("valid"), rel
    return root


@pytest.fixture(scope="module")
def tally(request: pytest.FixtureRequest) -> Counter:
    """(kind, mutation, outcome) -> examples; printed, and kept in the cache, at the end."""
    counts: Counter = Counter()
    yield counts
    table: dict[str, Any] = {}
    for (kind, mutation, outcome), n in sorted(counts.items()):
        by_kind = table.setdefault(kind, {"total": 0, "outcomes": Counter(), "mutations": {}})
        by_kind["total"] += n
        by_kind["outcomes"][outcome] += n
        by_kind["mutations"].setdefault(mutation, Counter())[outcome] += n
    if getattr(request.config, "cache", None) is not None:  # not with -p no:cacheprovider
        request.config.cache.set("sphstudy/fuzz_tally", table)
    print("\nfuzzed spec inputs per kind and outcome (by mutation below):")
    for kind, by_kind in table.items():
        print(f"  {kind}: {by_kind['total']} inputs")
        for outcome, n in sorted(by_kind["outcomes"].items()):
            print(f"    {n:6d}  {outcome}")
        for mutation, outcomes in sorted(by_kind["mutations"].items()):
            counts_text = ", ".join(f"{o} {n}" for o, n in sorted(outcomes.items()))
            print(f"      {mutation}: {counts_text}")


def _judged(kind: str, path: Path) -> tuple[str, float]:
    """(outcome, seconds) of judging `path`: valid, or a SpecError naming the file."""
    start = time.perf_counter()
    try:
        outcome = _judge(kind, path)
    except SpecError as exc:
        lines = exc.lines()
        assert lines and all(line.startswith(f"{path}: ") for line in lines), lines
        outcome = type(exc).__name__
    return outcome, time.perf_counter() - start


def _fuzz_one(kind: str, tree: Path, tally: Counter, draw: Any) -> None:
    rel, mutation, raw = _mutant(draw, kind)
    original = tree / rel
    path = original.with_name(original.stem + ".fuzz.yaml")
    path.write_bytes(raw)
    try:
        before = _snapshot(tree)
        outcome, elapsed = _judged(kind, path)
        if elapsed >= BUDGET_S:  # a slow input is slow again; a pause of this machine is not
            elapsed = min(elapsed, _judged(kind, path)[1])
        assert _snapshot(tree) == before, "loading wrote or changed a file"
        assert elapsed < BUDGET_S, f"{mutation} of {rel} took {elapsed:.2f} s ({outcome})"
        tally[(kind, mutation, outcome)] += 1
    finally:
        path.unlink()


def _fuzz(kind: str, tree: Path, tally: Counter, examples: dict[str, int],
          base: settings) -> None:
    """Judge `examples[kind]` mutants of `kind` under the settings `base`."""
    @settings(base, max_examples=examples[kind])
    @given(st.data())
    def fuzz(data):
        _fuzz_one(kind, tree, tally, data.draw)

    fuzz()


@pytest.mark.parametrize("kind", KINDS)
def test_fuzzed_specs_are_valid_or_spec_errors(kind, tree, tally):
    """A few hundred mutants, the same ones every run (derandomized)."""
    _fuzz(kind, tree, tally, CI_EXAMPLES, CI)


@pytest.mark.slow
@pytest.mark.long
@pytest.mark.parametrize("kind", KINDS)
def test_many_fuzzed_specs_are_valid_or_spec_errors(kind, tree, tally):
    """Thousands of mutants, new ones every run."""
    _fuzz(kind, tree, tally, SLOW_EXAMPLES, SLOW)
