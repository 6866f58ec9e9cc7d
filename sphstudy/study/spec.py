"""The study spec: base run specs and the axes swept over them (YAML, JSON Schema
``schemas/study_spec.schema.json``).

A study names a ``base`` run spec (a path relative to the study file, or an inline
mapping) and ``axes``, each a dotted ``field`` of the run spec with its ``values`` (or a
``linspace`` / ``logspace``). Axes combine as a product; axes sharing a ``zip`` name are
zipped (equal lengths) and act as one axis of that product. Named ``cases`` (each a base
of its own with fields ``set`` on it) form one more dimension, ``case``, in front.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..spec.errors import SpecProblems
from ..spec.types import JsonData, Real

__all__ = ["Axis", "Range", "StudyCase", "StudySpec"]

# --- the study spec ------------------------------------------------------------


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Range(_Model):
    """`num` evenly spaced values from `start` to `stop`, both included."""

    start: Real = Field(description="First value.")
    stop: Real = Field(description="Last value.")
    num: Annotated[int, Field(ge=1)] = Field(description="Number of values (at least 1).")

    @model_validator(mode="after")
    def _finite_width(self) -> Range:
        # numpy would fill the values with inf and nan
        if not math.isfinite(self.stop - self.start):
            raise ValueError("start and stop are too far apart: stop - start is not a "
                             "finite number")
        return self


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
    values: list[JsonData] | None = Field(
        default=None, description="The values of the field, in order (strings, numbers, "
        "booleans, null, lists and mappings: what JSON holds)."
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

    @property
    def size(self) -> int:
        """How many values this axis sweeps, counted without making them."""
        if self.values is not None:
            return len(self.values)
        return (self.linspace or self.logspace).num

    def resolved_values(self) -> list[Any]:
        """The list of values this axis sweeps (:attr:`size` of them: count first)."""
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
    set: dict[str, JsonData] = Field(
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
        "given), except those sharing a `zip` name, which are zipped. Cases that are the "
        "same run (welded at every factor, partial at factor 0 and welded) run once.",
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

