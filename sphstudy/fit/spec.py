"""The fit spec: run-spec fields fitted to a reference (YAML, JSON Schema
``schemas/fit_spec.schema.json``).

A fit names a ``base`` run spec, one or two ``parameters`` (dotted fields with bounds),
a ``reference`` (a run computed like the model, or a measured time series in a CSV or
netCDF file), the ``objective`` (which recorded series, which norm and scale) and the
``search`` settings. Checks that need the run specs or the reference file are in
:mod:`.load`; these models check the fit spec alone.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..spec.errors import SpecProblems
from ..spec.types import Identifier, NonNegativeInt, PositiveInt, Real
from ..study.spec import Axis

__all__ = ["Column", "FitSpec", "Measure", "Objective", "Parameter", "Reference", "Search",
           "Selection"]

Pair = Annotated[list[Real], Field(min_length=2, max_length=2)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Parameter(_Model):
    """One fitted run-spec field and the interval searched."""

    field: str = Field(min_length=1, description="Dotted path of a numeric run-spec field "
                       "(`coupling.factor`, `regions.flyer.velocity.0`, "
                       "`materials.eos.cu.c0`).")
    bounds: Pair = Field(description="[lo, hi] with lo < hi: the interval searched; the run "
                         "spec must be valid at both ends.")

    @model_validator(mode="after")
    def _ordered(self) -> Parameter:
        lo, hi = self.bounds
        if not lo < hi:
            raise SpecProblems([(("bounds",), f"empty or reversed bounds [{lo:g}, {hi:g}]: "
                                 "give [lo, hi] with lo < hi")])
        if not math.isfinite(hi - lo):  # the search steps across the width
            raise SpecProblems([(("bounds",), f"bounds [{lo:g}, {hi:g}] are too far apart: "
                                 "their width is not a finite number")])
        return self


class Column(_Model):
    """A column of a CSV file or a variable of a netCDF file, and its units."""

    name: str = Field(min_length=1, description="Column name (CSV header) or variable name "
                      "(netCDF).")
    units: str | None = Field(default=None, description="Units, as pint or CF writes them "
                              "(`us`, `m/s`, `cm s-1`, `GPa`); absent means the netCDF "
                              "variable's `units` attribute (needed for CSV).")


class Reference(_Model):
    """What the model is fitted to: exactly one of `run` or `file`."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["run"]}, {"required": ["file"]}]})

    run: str | dict[str, Any] | None = Field(
        default=None, description="A reference run spec (a path relative to the fit file, "
        "or a mapping), computed into the fit's case store like the model.")
    axes: list[Axis] = Field(
        default=[], description="Study axes over the reference run spec (a product, as in a "
        "study): one fit per reference point, all sharing the store and the first batch. "
        "Only with `run`.")
    file: str | None = Field(
        default=None, description="A measured time series: a CSV file (header row, comma "
        "separated, `#` comment lines) or a netCDF file, relative to the fit file.")
    time: Column | None = Field(default=None, description="The time column (with `file`).")
    value: Column | None = Field(default=None, description="The value column (with `file`).")

    @model_validator(mode="after")
    def _one_source(self) -> Reference:
        problems = []
        if (self.run is None) == (self.file is None):
            problems.append(((), "give exactly one of run or file"))
        if self.file is not None:
            problems += [((name,), f"a file reference needs its {name} column")
                         for name in ("time", "value") if getattr(self, name) is None]
            if self.axes:
                problems.append((("axes",), "reference axes need a run reference"))
        if self.run is not None:
            problems += [((name,), "only a file reference has columns")
                         for name in ("time", "value") if getattr(self, name) is not None]
        if problems:
            raise SpecProblems(problems)
        return self


class Selection(_Model):
    """One recorded series of a run: a history, interface or probe variable, and the
    entry of each dimension it has besides time."""

    variable: str = Field(min_length=1, description="A history or interface variable "
                          "(`group_velocity`, `interface_gap`, `total_momentum`), or a "
                          "per-particle variable of `probe`.")
    probe: str | None = Field(default=None, description="The probe recording `variable`.")
    group_pair: str | None = Field(default=None, description="`a-b` for interface variables; "
                                   "absent means the first pair.")
    group: str | None = Field(default=None, description="The group, for group_* variables.")
    region: str | None = Field(default=None, description="The region, for region_* variables.")
    component: NonNegativeInt | None = Field(
        default=None, description="Index of the vector component (x = 0), pair count or "
        "stress component; absent means 0.")


class Objective(Selection):
    """The misfit between the model's series and the reference's, on the reference's times."""

    window: Pair | None = Field(default=None, description="[t0, t1]: the times compared "
                                "(the spec's time unit); absent means the whole reference.")
    norm: Literal["l2", "l1", "linf"] = Field(default="l2", description="`l2`: RMS of the "
                                              "residuals; `l1`: their mean magnitude; `linf`: "
                                              "the largest.")
    scale: Literal["relative", "absolute"] = Field(
        default="relative", description="`relative`: residuals over the RMS of the reference "
        "in the window; `absolute`: in the variable's units.")

    @model_validator(mode="after")
    def _ordered_window(self) -> Objective:
        if self.window is not None and not self.window[0] < self.window[1]:
            raise SpecProblems([(("window",), "give [t0, t1] with t0 < t1")])
        return self


class Measure(Selection):
    """A scalar reported (not fitted) for the best fit and the reference run."""

    name: Identifier | None = Field(default=None, description="Its name in fit.nc; absent "
                                    "means `<statistic>_<variable>`.")
    statistic: Literal["final", "max", "min", "mean"] = Field(
        default="final", description="Of the whole series: its last value, largest, "
        "smallest or time-weighted mean.")

    @property
    def label(self) -> str:
        return self.name or f"{self.statistic}_{self.variable}"


class Search(_Model):
    """How the parameters are searched: a grid batch, then scipy.optimize from its best."""

    grid: PositiveInt | list[PositiveInt] | None = Field(
        default=None, description="Grid points per parameter of the first batch (one "
        "number for all, or one per parameter; at least 3); absent means 7 for one "
        "parameter, 5 x 5 for two.")
    tolerance: Annotated[float, Field(gt=0, lt=1)] = Field(
        default=1e-3, description="Parameter tolerance (scipy's xatol) as a fraction of "
        "each parameter's bounds width.")
    max_evaluations: PositiveInt = Field(
        default=100, description="Most model evaluations of one fit, grid included.")

    def points(self, parameters: int) -> list[int]:
        """Grid points along each of `parameters` parameters."""
        if self.grid is None:
            return [7] if parameters == 1 else [5] * parameters
        return list(self.grid) if isinstance(self.grid, list) else [self.grid] * parameters


class FitSpec(_Model):
    """A fit of one or two run-spec fields of a base run to a reference."""

    title: str = Field(default="sphstudy fit", description="Title of the fit and its outputs.")
    base: str | dict[str, Any] = Field(description="The model's run spec: a path to a YAML "
                                       "run spec (relative to the fit file) or a mapping.")
    parameters: Annotated[list[Parameter], Field(min_length=1, max_length=2)] = Field(
        description="The fitted fields (one or two, different).")
    reference: Reference = Field(description="What the model is fitted to.")
    objective: Objective = Field(description="The misfit minimised.")
    measures: list[Measure] = Field(default=[], description="Scalars reported for the best "
                                    "fit and the reference run (e.g. the final interface_gap).")
    search: Search = Field(default=Search(), description="Grid and optimiser settings.")

    @model_validator(mode="after")
    def _consistent(self) -> FitSpec:
        problems = []
        seen: dict[str, int] = {}
        for i, p in enumerate(self.parameters):
            if p.field in seen:
                problems.append((("parameters", i, "field"),
                                 f"{p.field} is already parameters.{seen[p.field]}"))
            seen.setdefault(p.field, i)
        grid = self.search.points(len(self.parameters))
        if len(grid) != len(self.parameters):
            problems.append((("search", "grid"), f"give one number or {len(self.parameters)}"))
        elif min(grid) < 3:
            problems.append((("search", "grid"), "at least 3 points per parameter"))
        else:
            size = 1
            for n in grid:
                size *= n
            if self.search.max_evaluations <= size:
                problems.append((("search", "max_evaluations"),
                                 f"must exceed the grid's {size} evaluations"))
        names: dict[str, int] = {}
        for i, m in enumerate(self.measures):
            if m.label in names:
                problems.append((("measures", i), f"{m.label!r} is also measures.{names[m.label]}"))
            names.setdefault(m.label, i)
        if problems:
            raise SpecProblems(problems)
        return self
