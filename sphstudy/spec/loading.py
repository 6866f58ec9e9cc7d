"""Read, validate and write run specs as YAML.

Every failure (a missing file, bad YAML, a top level that is not a mapping,
a key given twice in one mapping, an invalid field) is a `SpecError` naming
the file, so the CLI can print it and stop without a traceback.

YAML is read with `SpecLoader`, PyYAML's safe loader with two changes:

- numbers in exponent notation without a dot or an exponent sign (`1e5`,
  `2.75e9`, `5e-7`) are floats, as in YAML 1.2, not the strings YAML 1.1
  makes of them;
- a key given twice in one mapping (two regions of the same name) is an
  error naming the key, its path and both lines, not a silent overwrite.

Every input is judged quickly, so that a broken or hostile file is an error, not a hang:
a file of more than `MAX_SPEC_BYTES`, nesting deeper than `MAX_DEPTH` (aliases
included), an alias inside the collection it names, and aliases adding more than
`MAX_ALIAS_NODES` nodes are refused before anything is constructed.
"""

from __future__ import annotations

import re
import stat
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

from .errors import SpecError, from_validation_error
from .models import RunSpec

M = TypeVar("M", bound=pydantic.BaseModel)

__all__ = ["MAX_ALIAS_NODES", "MAX_DEPTH", "MAX_SPEC_BYTES", "SpecDumper", "SpecLoader",
           "dump_spec", "file_kind", "load_spec", "load_yaml", "parse_spec"]

#: Deepest nesting of mappings and lists, counted through aliases: a spec needs fewer
#: than ten levels; deeper input would exhaust the recursion of the YAML composer.
MAX_DEPTH = 64
#: Most nodes that aliases may add to a document (an alias of a list of n nodes adds
#: n): more is a "billion laughs" expansion, not a spec.
MAX_ALIAS_NODES = 100_000
#: Largest spec file read: the pure-Python YAML parser reads about 250 kB a second, and
#: the specs here are under 4 kB.
MAX_SPEC_BYTES = 256 * 1024

_FLOAT_TAG = "tag:yaml.org,2002:float"
_MERGE_TAG = "tag:yaml.org,2002:merge"

#: YAML 1.1's float pattern with the dot and the exponent sign made optional
#: (`1e5`, `2.75e9`, `.5e3`); a plain integer still has no exponent, so it stays an int.
_FLOAT = re.compile(
    r"""^(?:
        [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
      | [-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
      | [-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
      | [-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
      | [-+]?\.(?:inf|Inf|INF)
      | \.(?:nan|NaN|NAN)
    )$""",
    re.X,
)


class SpecLoader(yaml.SafeLoader):
    """Safe YAML loader reading `1e5`-style numbers as floats (see the module docstring),
    refusing nesting deeper than `MAX_DEPTH`, aliases inside their own anchor, integers
    beyond the range of a float and scalars its tag does not fit (`!!bool maybe`)."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._open: list[str | None] = []  # anchors of the collections being composed
        self._deepest: list[int] = []  # the tallest child of each, in collections
        self._height: dict[str, int] = {}  # an anchored collection's, aliases expanded

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        """Refuse, as they are met, an alias to an open collection (a cycle) and a
        collection nested deeper than `MAX_DEPTH`, aliases expanded, before the recursion
        goes deeper: a chain of 2000 merges stops at its 64th line, not after the last."""
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise yaml.composer.ComposerError(
                    None, None, f"alias *{event.anchor} lies inside the collection it names "
                    "(a recursive structure)", event.start_mark)
            self._taller(self._height.get(event.anchor, 0), event.start_mark)
        if not isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            return super().compose_node(parent, index)
        if len(self._open) >= MAX_DEPTH:
            raise _too_deep(event.start_mark)
        self._open.append(event.anchor)
        self._deepest.append(0)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._open.pop()
            height = 1 + self._deepest.pop()
        if event.anchor is not None:
            self._height[event.anchor] = height
        self._taller(height, event.start_mark)
        return node

    def _taller(self, height: int, mark: yaml.Mark) -> None:
        """A child of the given height in the innermost open collection."""
        if len(self._open) + height > MAX_DEPTH:
            raise _too_deep(mark)
        if self._deepest:
            self._deepest[-1] = max(self._deepest[-1], height)

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        """An integer, refused beyond the range of a float (`0x` followed by a thousand
        digits): no spec number is that large, and Python cannot print one of more than
        4300 digits."""
        value = super().construct_yaml_int(node)
        if abs(value) >= _TOO_LARGE:
            raise yaml.constructor.ConstructorError(
                None, None, "integer beyond the range of a float (about 1.8e308)",
                node.start_mark)
        return value


_TOO_LARGE = 2**1024


def _checked_scalar(name: str, construct: Callable[[Any, yaml.Node], Any]
                    ) -> Callable[[Any, yaml.Node], Any]:
    """`construct` of PyYAML's `!!name` scalars, failing as a `ConstructorError` at the
    scalar: given an explicit tag, PyYAML's own fail with a bare KeyError (`!!bool
    maybe`), IndexError (`!!int ''`) or AttributeError (`!!timestamp x`)."""

    def checked(loader: Any, node: yaml.Node) -> Any:
        try:
            return construct(loader, node)
        except (AttributeError, IndexError, KeyError, OverflowError, ValueError) as exc:
            value = str(node.value)
            shown = value if len(value) <= 40 else value[:37] + "..."
            detail = f" ({exc})" if type(exc) is ValueError else ""  # `month must be in 1..12`
            raise yaml.constructor.ConstructorError(
                None, None, f"invalid YAML value {shown!r} for !!{name}{detail}",
                node.start_mark) from None

    return checked


for _name in ("bool", "int", "float", "timestamp"):
    _tag = f"tag:yaml.org,2002:{_name}"
    _construct = getattr(SpecLoader, f"construct_yaml_{_name}")
    SpecLoader.add_constructor(_tag, _checked_scalar(_name, _construct))


class SpecDumper(yaml.SafeDumper):
    """Safe YAML dumper that quotes strings `SpecLoader` would read as numbers (`"1e5"`)."""


# Replace the float resolver in place (same position, so int still comes after it).
for _cls in (SpecLoader, SpecDumper):
    _cls.yaml_implicit_resolvers = {
        first: [(tag, _FLOAT if tag == _FLOAT_TAG else regexp) for tag, regexp in resolvers]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    for _first in "-+0123456789.":
        _resolvers = _cls.yaml_implicit_resolvers.setdefault(_first, [])
        if not any(tag == _FLOAT_TAG for tag, _ in _resolvers):
            _resolvers.insert(0, (_FLOAT_TAG, _FLOAT))


def _too_deep(mark: yaml.Mark) -> yaml.YAMLError:
    return yaml.composer.ComposerError(
        None, None, f"nesting deeper than {MAX_DEPTH} levels of mappings and lists", mark)


def load_yaml(text: str, source: str | None = None) -> Any:
    """Parse YAML `text` with `SpecLoader`; raise `SpecError` on bad YAML or duplicate keys."""
    try:
        loader = SpecLoader(text)
    except yaml.reader.ReaderError as exc:  # a control character, checked up front
        raise SpecError([("", _reader_reason(exc, text))], source) from None
    try:
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            _check_expansion(node)
            problems = list(_duplicate_keys(loader, node))
            if problems:
                raise SpecError(problems, source)
            return loader.construct_document(node)
        except yaml.YAMLError as exc:
            raise SpecError([("", _yaml_reason(exc))], source) from None
        except (ValueError, OverflowError) as exc:  # `2024-13-45`, `!!float abc`, ...
            raise SpecError([("", f"invalid YAML value: {exc}")], source) from None
    finally:
        loader.dispose()


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a composed document that aliases make larger by more than `MAX_ALIAS_NODES`
    nodes, before construction expands it (`SpecLoader` has refused cycles and depth).

    The composed tree is a DAG; the expanded size is found for each node once, walking it
    iteratively in post-order.
    """
    size: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in size:
            continue
        children = _children(node)
        if not done:
            stack.append((node, True))
            stack.extend((child, False) for child in children if id(child) not in size)
            continue
        size[id(node)] = 1 + sum(size[id(c)] for c in children)
    added = size[id(root)] - len(size)
    if added > MAX_ALIAS_NODES:
        raise yaml.composer.ComposerError(
            None, None, f"aliases expand the document by {added} nodes, more than the limit "
            f"of {MAX_ALIAS_NODES}", root.start_mark)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [child for pair in node.value for child in pair]
    return []


def _duplicate_keys(loader: SpecLoader, root: yaml.Node) -> Iterator[tuple[str, str]]:
    """(path, reason) for every key given twice in one mapping, walking the composed tree.

    Keys are compared as the values they construct to (so `1` and `0x1` collide, as they
    would in the dict); merge keys (`<<`) are left alone, since they may be overridden.
    """
    seen_nodes: set[int] = set()
    stack: list[tuple[yaml.Node, tuple[str | int, ...]]] = [(root, ())]
    while stack:
        node, loc = stack.pop()
        if id(node) in seen_nodes:  # an alias of a node already walked (or a cycle)
            continue
        seen_nodes.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((item, (*loc, index)) for index, item in reversed(list(enumerate(node.value))))
        elif isinstance(node, yaml.MappingNode):
            first_line: dict[Any, int] = {}
            children = []
            for key_node, value_node in node.value:
                if key_node.tag == _MERGE_TAG or not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = loader.construct_object(key_node)
                mark = key_node.start_mark
                line = mark.line + 1
                try:
                    earlier = first_line.get(key)
                except TypeError:  # unhashable: construction reports it
                    continue
                if earlier is not None:
                    path = ".".join(str(part) for part in (*loc, key))
                    yield path, (f"duplicate key {key!r} at line {line}, column "
                                 f"{mark.column + 1} (already given at line {earlier})")
                else:
                    first_line[key] = line
                children.append((value_node, (*loc, key)))
            stack.extend(reversed(children))


def read_text(path: str | Path, what: str = "spec") -> str:
    """The UTF-8 text of `path`, or a `SpecError` naming the file and why it cannot be read.

    Only a regular file of at most `MAX_SPEC_BYTES` is read: a device or a pipe could
    block or never end, and a huge file would take minutes to parse.
    """
    source = str(path)
    try:
        reason = not_a_regular_file(path, what)
        if reason is not None:
            raise SpecError([("", reason)], source)
        with open(path, "rb") as file:  # not more: a /proc file may never end
            data = file.read(MAX_SPEC_BYTES + 1)
        if len(data) > MAX_SPEC_BYTES:
            raise SpecError([("", f"larger than {MAX_SPEC_BYTES} bytes, too large for a "
                                  f"{what} file")], source)
        return universal_newlines(data.decode("utf-8"))
    except FileNotFoundError:
        raise SpecError([("", "file not found")], source) from None
    except UnicodeDecodeError as exc:
        raise SpecError([("", f"not UTF-8 text ({exc.reason} at byte {exc.start}, "
                              f"{_position(exc.object, exc.start)})")], source) from None
    except ValueError as exc:  # a NUL or an unpaired surrogate in the path
        raise SpecError([("", f"not a usable file name: {exc}")], source) from None
    except OSError as exc:
        raise SpecError([("", f"cannot read the file: {exc.strerror or exc}")], source) from None


#: Which of the project's YAML files a mapping is, told by a top-level key only that kind
#: has; any other mapping is a run spec.
_KIND_KEYS = (("fit", "parameters"), ("study", "axes"), ("study", "cases"))


def file_kind(data: Any) -> str:
    """``run``, ``study`` or ``fit``: the kind of spec file whose parsed YAML is `data`."""
    if isinstance(data, dict):
        for kind, key in _KIND_KEYS:
            if key in data:
                return kind
    return "run"


def universal_newlines(text: str) -> str:
    """`text` with CR LF and lone CR line ends as LF, as a file opened in text mode reads."""
    return text.replace("\r\n", "\n").replace("\r", "\n")


def not_a_regular_file(path: str | Path, what: str) -> str | None:
    """Why `path` is no `what` file to read: a directory, or a device or pipe (which could
    block or never end); None for a regular file, or one that cannot be examined (opening
    it says why)."""
    try:
        mode = Path(path).stat().st_mode
    except (OSError, ValueError):
        return None
    if stat.S_ISDIR(mode):
        return f"is a directory, not a {what} file"
    if not stat.S_ISREG(mode):
        return f"is not a regular file, so not a {what} file"
    return None


def _position(data: str | bytes, offset: int) -> str:
    """``line L, column C`` of the character or byte at `offset` of `data`."""
    newline = b"\n" if isinstance(data, bytes) else "\n"
    line = data.count(newline, 0, offset) + 1
    column = offset - (data.rfind(newline, 0, offset) + 1) + 1
    return f"line {line}, column {column}"


def load_spec(path: str | Path) -> RunSpec:
    """Read a YAML run spec from `path` and validate it."""
    source = str(path)
    text = read_text(path)
    return parse_spec(load_yaml(text, source), source)


def validate_mapping(model: type[M], data: Any, source: str | None, kind: str) -> M:
    """`data` (parsed YAML) validated as a `model`, the `kind` of file it is (``spec``,
    ``study``, ``fit``); a `SpecError` with field paths, `source` naming the file."""
    if not isinstance(data, dict):
        what = "the file is empty" if data is None else f"got {_kind(data)}"
        raise SpecError([("", f"expected a mapping of {kind} fields at top level; {what}")],
                        source)
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise from_validation_error(exc, source, data) from None


def parse_spec(data: Any, source: str | None = None) -> RunSpec:
    """Validate already-parsed spec data (a mapping); `source` names it in errors."""
    return validate_mapping(RunSpec, data, source, "spec")


def dump_spec(spec: RunSpec) -> str:
    """The full spec (defaults included) as YAML text that `parse_spec` reads back."""
    data = spec.model_dump(mode="json", by_alias=True)
    # Innermost lists and mappings in flow style: `velocity: [0.0, 100000.0, 0.0]`.
    return yaml.dump(data, Dumper=SpecDumper, sort_keys=False, allow_unicode=True,
                     default_flow_style=None)


def _reader_reason(exc: yaml.reader.ReaderError, text: str) -> str:
    """PyYAML's reason for a character it refuses, at its line and column in `text`."""
    code = exc.character if isinstance(exc.character, int) else ord(exc.character)
    return (f"invalid YAML at {_position(text, exc.position)}: character #x{code:04x} is "
            f"not allowed ({exc.reason})")


def _yaml_reason(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    detail = f"{problem} ({context})" if context else problem
    if mark is None:
        return f"invalid YAML: {detail}"
    return f"invalid YAML at line {mark.line + 1}, column {mark.column + 1}: {detail}"


def _kind(data: Any) -> str:
    if isinstance(data, list):
        return "a list"
    if isinstance(data, str):
        return "a string"
    return f"a {type(data).__name__}"
