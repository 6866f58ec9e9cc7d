"""Annotated field types and the base model shared by every spec model.

Every model forbids unknown keys (a typo must not be silently ignored) and every number
must be finite; YAML's yes/no/on/off booleans are refused where a number is expected.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Annotated, Any

from pydantic import AfterValidator, AllowInfNan, BaseModel, BeforeValidator, ConfigDict, Field

from .errors import Loc, SpecProblems

_IDENTIFIER = r"^[A-Za-z][A-Za-z0-9_-]*$"


def _not_bool(value: Any) -> Any:
    # YAML turns yes/no/on/off into booleans; a number field must not take them as 1/0.
    if isinstance(value, bool):
        raise ValueError("expected a number, not a boolean")
    return value


def _pad_to_3d(vector: list[float]) -> list[float]:
    return [*vector, *([0.0] * (3 - len(vector)))]


def _identifier(name: str) -> str:
    if not re.fullmatch(_IDENTIFIER, name):
        raise ValueError(
            f"{name!r} is not a valid name: use letters, digits, _ and -, starting with a letter"
        )
    return name


def no_duplicates(items: list[Any]) -> list[Any]:
    seen: set[Any] = set()
    problems = []
    for index, item in enumerate(items):
        if item in seen:
            problems.append(((index,), f"{item!r} is listed twice"))
        seen.add(item)
    if problems:
        raise SpecProblems(problems)
    return items


def json_problems(value: Any) -> Iterator[tuple[Loc, str]]:
    """(location, reason) of each part of `value` that JSON cannot hold: what YAML tags
    make (a date, bytes, a set) and keys that are not strings. A run spec travels to its
    workers and into datasets as JSON, so its mapping must be JSON as it is."""
    stack: list[tuple[Loc, Any]] = [((), value)]
    while stack:
        loc, node = stack.pop()
        if isinstance(node, dict):
            for key, item in node.items():
                if isinstance(key, str):
                    stack.append(((*loc, key), item))
                else:
                    yield (*loc, str(key)), f"a key must be a string, not {type(key).__name__}"
        elif isinstance(node, list):
            stack.extend(((*loc, index), item) for index, item in enumerate(node))
        elif not isinstance(node, (str, int, float, type(None))):
            yield loc, (f"{type(node).__name__} is not a spec value (use a string, number, "
                        "list or mapping)")


def _json_only(value: Any) -> Any:
    problems = list(json_problems(value))
    if problems:
        raise SpecProblems(problems)
    return value


# The bool check wraps the constraints (it comes last) so that the JSON Schema shows them.
_FINITE = AllowInfNan(False)
_NOT_BOOL = BeforeValidator(_not_bool)

Real = Annotated[float, _FINITE, _NOT_BOOL]
"""A finite float: inf and nan are refused everywhere in a spec."""
PositiveFloat = Annotated[float, _FINITE, Field(gt=0), _NOT_BOOL]
NonNegativeFloat = Annotated[float, _FINITE, Field(ge=0), _NOT_BOOL]
NonPositiveFloat = Annotated[float, _FINITE, Field(le=0), _NOT_BOOL]
Fraction = Annotated[float, _FINITE, Field(gt=0, le=1), _NOT_BOOL]
# Integers are counts, indexes, seeds and priorities, which the solver holds in 64 bits.
_INT64 = Field(ge=-(2**63), le=2**63 - 1)
_UINT63 = Field(le=2**63 - 1)
Int = Annotated[int, _INT64, _NOT_BOOL]
PositiveInt = Annotated[int, Field(gt=0), _UINT63, _NOT_BOOL]
NonNegativeInt = Annotated[int, Field(ge=0), _UINT63, _NOT_BOOL]

Vector = Annotated[list[Real], Field(min_length=1, max_length=3), AfterValidator(_pad_to_3d)]
"""1 to 3 numbers (x, y, z); missing trailing components are 0, stored as 3."""
Corner = Annotated[list[Real], Field(min_length=1, max_length=3)]

Identifier = Annotated[
    str, AfterValidator(_identifier), Field(json_schema_extra={"pattern": _IDENTIFIER})
]
"""A name users write and refer to: letters, digits, _ and -, starting with a letter."""

JsonData = Annotated[Any, AfterValidator(_json_only)]
"""Any value JSON can hold (YAML's dates, bytes and sets are refused where they are)."""


class SpecModel(BaseModel):
    """Base of all spec models: unknown keys are errors, floats must be finite."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
