"""Annotated field types and the base model shared by every spec model.

Every model forbids unknown keys (a typo must not be silently ignored) and every number
must be finite; YAML's yes/no/on/off booleans are refused where a number is expected.
"""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import AfterValidator, AllowInfNan, BaseModel, BeforeValidator, ConfigDict, Field

from .errors import SpecProblems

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


# The bool check wraps the constraints (it comes last) so that the JSON Schema shows them.
_FINITE = AllowInfNan(False)
_NOT_BOOL = BeforeValidator(_not_bool)

Real = Annotated[float, _FINITE, _NOT_BOOL]
"""A finite float: inf and nan are refused everywhere in a spec."""
PositiveFloat = Annotated[float, _FINITE, Field(gt=0), _NOT_BOOL]
NonNegativeFloat = Annotated[float, _FINITE, Field(ge=0), _NOT_BOOL]
NonPositiveFloat = Annotated[float, _FINITE, Field(le=0), _NOT_BOOL]
Fraction = Annotated[float, _FINITE, Field(gt=0, le=1), _NOT_BOOL]
Int = Annotated[int, _NOT_BOOL]
PositiveInt = Annotated[int, Field(gt=0), _NOT_BOOL]
NonNegativeInt = Annotated[int, Field(ge=0), _NOT_BOOL]

Vector = Annotated[list[Real], Field(min_length=1, max_length=3), AfterValidator(_pad_to_3d)]
"""1 to 3 numbers (x, y, z); missing trailing components are 0, stored as 3."""
Corner = Annotated[list[Real], Field(min_length=1, max_length=3)]

Identifier = Annotated[
    str, AfterValidator(_identifier), Field(json_schema_extra={"pattern": _IDENTIFIER})
]
"""A name users write and refer to: letters, digits, _ and -, starting with a letter."""


class SpecModel(BaseModel):
    """Base of all spec models: unknown keys are errors, floats must be finite."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
