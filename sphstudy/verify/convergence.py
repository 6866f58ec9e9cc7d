"""Error against resolution and run time, from a verification study's dataset.

A verification study sweeps ``particles.spacing`` (the ``spacing`` dimension) and any
method options (kernel, viscosity, h, or named cases); every case records the error
measures of ``variables.VERIFICATION`` and its wall time. For each combination of the
other dimensions (a *line*) this module fits, by least squares in log-log over the
cases with a finite positive error:

* the observed convergence order ``p``: ``error ~ spacing^p``;
* the cost exponent ``q``: ``error ~ wall_time^-q``, and from the same fit the error
  reached in one second of run time, ``error(1 s)``.

Nothing is recomputed: the dataset alone is enough.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr
from rich.table import Table

from ..variables import VERIFICATION as MEASURES

__all__ = ["RESOLUTION", "Line", "convergence_lines", "convergence_table", "dim_parts",
           "fit_power", "value_text"]

#: The study dimension that holds the resolution.
RESOLUTION = "spacing"


@dataclass
class Line:
    """One method option's cases along the resolution, with its fits per measure."""

    label: str
    spacing: np.ndarray
    wall_time: np.ndarray
    errors: dict[str, np.ndarray]
    order: dict[str, float]  # p of error ~ spacing^p
    cost: dict[str, float]  # q of error ~ wall_time^-q
    at_one_second: dict[str, float]  # fitted error at 1 s of wall time
    #: The line's position along each other study dimension (dimension -> index).
    at: dict[str, int] = field(default_factory=dict)


def fit_power(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(slope, intercept) of log y against log x over finite positive pairs (NaN when
    fewer than two)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if ok.sum() < 2:
        return np.nan, np.nan
    slope, intercept = np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)
    return float(slope), float(intercept)


def convergence_lines(ds: xr.Dataset) -> list[Line]:
    """Every line of a verification dataset; empty when it has no errors or no spacing."""
    measures = [m for m in MEASURES if m in ds]
    if not measures or RESOLUTION not in ds["status"].dims:
        return []
    others = [d for d in ds["status"].dims if d != RESOLUTION]
    cases = ds[["wall_time", *measures]]
    spacing = np.asarray(ds[RESOLUTION].values, float)
    lines = []
    for index in np.ndindex(*(ds.sizes[d] for d in others)):
        at = dict(zip(others, (int(i) for i in index)))
        one = cases.isel(at).transpose(RESOLUTION, ...)
        label = ", ".join(f"{d}={_value(ds, d, i)}" for d, i in at.items()) or "all"
        wall = np.asarray(one["wall_time"].values, float)
        errors = {m: np.asarray(one[m].values, float) for m in measures}
        order, cost, one_s = {}, {}, {}
        for m, e in errors.items():
            order[m] = fit_power(spacing, e)[0]
            slope, intercept = fit_power(wall, e)
            cost[m] = -slope
            one_s[m] = float(np.exp(intercept)) if np.isfinite(intercept) else np.nan
        lines.append(Line(label, spacing, wall, errors, order, cost, one_s, at))
    return lines


def _value(ds: xr.Dataset, dim: str, i: int) -> Any:
    """The value of `dim`'s own coordinate at `i` (the index where it has none)."""
    return ds[dim].values[i].item() if dim in ds.coords else i


def value_text(value: Any) -> str:
    """A coordinate value as text: booleans (an option such as ``gradient_correction``)
    as on/off, floats in the shortest form."""
    if isinstance(value, (bool, np.bool_)):
        return "on" if value else "off"
    if isinstance(value, (float, np.floating)):
        return f"{float(value):g}"
    if isinstance(value, np.generic):
        return str(value.item())
    return str(value)


def dim_parts(ds: xr.Dataset, dim: str, i: int) -> list[tuple[str, str]]:
    """(coordinate name, value text) of each coordinate along `dim` at position `i`: the
    dimension's own, or the fields of a zip group; (dim, i) where it has none."""
    names = [c for c in ds.coords if ds[c].dims == (dim,)]
    return [(c, value_text(ds[c].values[i])) for c in names] or [(dim, str(i))]


def _fmt(value: Any, spec: str = ".3g") -> str:
    return "—" if not np.isfinite(value) else format(value, spec)


def convergence_table(ds: xr.Dataset) -> Table | None:
    """Per line and measure: order p, cost exponent q, error at 1 s, finest error and its
    wall time. The line is given by one column per other study dimension (case, kernel,
    h, gradient correction on/off, ...), so that each method's rows, with and without
    the correction, read side by side. None when the dataset is not a verification study."""
    lines = convergence_lines(ds)
    if not lines:
        return None
    table = Table(title=f"{ds.attrs.get('title', 'study')}: error against resolution and run time")
    dims = list(lines[0].at)
    heads = [" / ".join(name for name, _ in dim_parts(ds, d, 0)) for d in dims] or ["line"]
    for name in (*heads, "measure"):
        table.add_column(name, justify="left")
    for name in ("order p", "cost q", "error at 1 s", "finest error", "finest wall (s)",
                 "coarsest error"):
        table.add_column(name, justify="right")
    for line in lines:
        finest = int(np.argmin(line.spacing))
        coarsest = int(np.argmax(line.spacing))
        where = [" / ".join(text for _, text in dim_parts(ds, d, i)) for d, i in line.at.items()]
        for m, e in line.errors.items():
            table.add_row(*(where or [line.label]), m, _fmt(line.order[m], ".2f"),
                          _fmt(line.cost[m], ".2f"), _fmt(line.at_one_second[m]),
                          _fmt(e[finest]), _fmt(line.wall_time[finest]), _fmt(e[coarsest]))
    return table
