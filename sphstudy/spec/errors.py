"""Errors for run specs that cannot be used, one line per problem a user can act on.

`SpecError` is what loading and validation raise: the file it came from and a
list of (field path, reason), the path spelt as the user wrote the spec
(`regions.projectile.density`, `output.probes.0.variables.1`).

`SpecProblems` is the internal carrier that lets a validator report several
problems at once, each at its own path (relative to the model that raises
it); `from_validation_error` unpacks it from pydantic's error list.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import pydantic

__all__ = [
    "DISCRIMINATORS",
    "Loc",
    "SpecError",
    "SpecProblems",
    "format_path",
    "from_validation_error",
]

#: A location inside a spec: mapping keys and list indexes, outermost first.
Loc = tuple[str | int, ...]

#: The keys that select a member of a tagged union in the spec (`type` of a
#: shape, `model` of an EOS or strength model). pydantic puts the selected tag
#: in error locations; it is dropped so paths read as the user wrote them.
DISCRIMINATORS = ("type", "model")

_VALUE_ERROR_PREFIXES = ("Value error, ", "Assertion failed, ")


def format_path(loc: Iterable[str | int]) -> str:
    """Join a location with dots, keeping list indexes as integers (`a.0.b`)."""
    return ".".join(str(part) for part in loc)


class SpecError(Exception):
    """A run spec that cannot be used; `str()` gives one `FILE: PATH: REASON` line per problem."""

    def __init__(self, problems: Iterable[tuple[str, str]], source: str | None = None):
        self.source: str | None = source
        self.problems: list[tuple[str, str]] = [(str(p), str(r)) for p, r in problems]
        super().__init__(str(self))

    def lines(self) -> list[str]:
        """The problems as `FILE: PATH: REASON` lines (empty parts left out)."""
        out = []
        for path, reason in self.problems:
            parts = [part for part in (self.source, path) if part]
            out.append(": ".join([*parts, reason]))
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())

    def __reduce__(self) -> tuple[Any, ...]:  # picklable across worker processes
        return (type(self), (self.problems, self.source))

    def __repr__(self) -> str:
        return f"SpecError(problems={self.problems!r}, source={self.source!r})"


class SpecProblems(ValueError):
    """Several problems found by one validator, each at a path relative to that validator's model.

    Raised inside pydantic validators; pydantic keeps the exception in the
    error's context, and `from_validation_error` turns it back into one
    problem per entry.
    """

    def __init__(self, problems: Iterable[tuple[Loc, str]]):
        self.problems: list[tuple[Loc, str]] = [(tuple(loc), reason) for loc, reason in problems]
        super().__init__(
            "; ".join(f"{format_path(loc)}: {r}" if loc else r for loc, r in self.problems)
        )

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.problems,))


def from_validation_error(
    exc: pydantic.ValidationError,
    source: str | None = None,
    data: Any = None,
) -> SpecError:
    """Convert pydantic's errors into a SpecError with paths as the user wrote them.

    `data` is the input that was validated. With it, the union tags pydantic
    inserts into locations (`regions.cylinder.shape.cylinder.radius`) are
    recognised exactly, by looking at the input, and dropped
    (`regions.cylinder.shape.radius`); without it they are kept.
    """
    problems: list[tuple[str, str]] = []
    for error in exc.errors():
        loc = tuple(error["loc"])
        carried = (error.get("ctx") or {}).get("error")
        if isinstance(carried, SpecProblems):
            entries = [(loc + rel, reason) for rel, reason in carried.problems]
        else:
            entries = [(loc, _strip_prefix(error["msg"]))]
        for full_loc, reason in entries:
            problems.append((format_path(_user_loc(full_loc, data)), reason))
    return SpecError(problems, source)


def _strip_prefix(message: str) -> str:
    for prefix in _VALUE_ERROR_PREFIXES:
        if message.startswith(prefix):
            return message[len(prefix):]
    return message


_MISSING = object()


def _user_loc(loc: Loc, data: Any) -> Loc:
    """Drop the `[key]` marker of dict-key errors and, walking `data`, union tags."""
    out: list[str | int] = []
    node = data if data is not None else _MISSING
    tag_taken = False  # a tag sits right where the union's input is, once
    for part in loc:
        if part == "[key]":
            continue
        if (
            not tag_taken
            and isinstance(part, str)
            and isinstance(node, Mapping)
            and any(node.get(key) == part for key in DISCRIMINATORS)
        ):
            tag_taken = True
            continue
        out.append(part)
        node = _child(node, part)
        tag_taken = False
    return tuple(out)


def _child(node: Any, part: str | int) -> Any:
    if isinstance(node, Mapping):
        return node.get(part, _MISSING)
    if isinstance(part, int) and isinstance(node, Sequence) and not isinstance(node, str):
        return node[part] if -len(node) <= part < len(node) else _MISSING
    return _MISSING
