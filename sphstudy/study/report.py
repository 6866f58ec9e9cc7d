"""A study's report: a table of its cases and PNG figures from ``DIR/study.nc``.

* :func:`case_table` -- a rich table, one row per case: axis values, status, wall time,
  steps, final interface gap and coupled fraction.
* :func:`plot_metrics` -- final interface metrics against the factor axis, one line per
  mode (only when the study has a ``factor`` dimension).
* :func:`plot_curves` -- history and probe series against time, every case overlaid.
* :func:`plot_error_vs_time` -- a verification study's errors against wall time, log-log,
  one line per method option, with the fitted orders (``convergence.py``).
* :func:`plot_stability_map` -- a stability study's cases against the criteria of
  ``stability.CRITERIA``: the failed one, and the measured values.
* :func:`write_report` -- every figure that applies into the study directory.

Figures are :class:`matplotlib.figure.Figure` objects on an Agg canvas, never pyplot.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from rich.table import Table

from ..plotting import save_figures
from ..verify.convergence import convergence_lines
from ..verify.stability import CRITERIA

__all__ = ["CURVES", "METRICS", "case_table", "plot_curves", "plot_error_vs_time",
           "plot_metrics", "plot_stability_map", "study_axes", "write_report"]

#: Final-time variables drawn against the factor.
METRICS = ("final_interface_gap", "final_com_separation", "final_interface_coupled_fraction")
#: Per-case measures shown in the case table when the dataset has them.
TABLE_MEASURES = ("error_l1", "error_plateau", "max_energy_error", "closest_pair")
#: History variables drawn against time for every case.
CURVES = ("interface_gap", "com_separation", "interface_coupled_fraction")


def _study_dims(ds: xr.Dataset) -> list[str]:
    return list(ds["status"].dims)


def _cases(ds: xr.Dataset, with_index: bool = False):
    """(label parts {coord: value}, selection) per case, in grid order; with_index adds
    the case's positional index under the part `_index`."""
    dims = _study_dims(ds)
    shape = [ds.sizes[d] for d in dims]
    coords = [c for c in ds.coords if set(ds[c].dims) <= set(dims) and ds[c].dims]
    for index in np.ndindex(*shape):
        sel = dict(zip(dims, index))
        case = ds.isel(sel)
        parts = {c: case[c].values.item() for c in coords}
        if with_index:
            parts["_index"] = sel
        yield parts, case


def _first(value: xr.DataArray) -> float:
    values = np.asarray(value.values, dtype=float).ravel()
    return float(values[0]) if values.size else float("nan")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return "—" if np.isnan(value) else f"{value:.4g}"
    return str(value)


def case_table(ds: xr.Dataset) -> Table:
    """One row per case: axis values, status, wall time, steps, the measures of
    :data:`TABLE_MEASURES` it has, final gap and coupled fraction, key and reason."""
    table = Table(title=ds.attrs.get("title", "study"))
    extra = [m for m in TABLE_MEASURES if m in ds]
    labels = None
    rows = []
    for parts, case in _cases(ds):
        if labels is None:
            labels = list(parts)
        gap = _first(case["final_interface_gap"]) if "final_interface_gap" in case else np.nan
        frac = (_first(case["final_interface_coupled_fraction"])
                if "final_interface_coupled_fraction" in case else np.nan)
        status = str(case["status"].values.item())
        style = {"completed": "green", "unstable": "yellow"}.get(status, "red")
        errors = [_fmt(float(case[m])) for m in extra]
        rows.append([*(_fmt(v) for v in parts.values()), f"[{style}]{status}[/]",
                     _fmt(float(case["wall_time"])), _fmt(float(case["steps"])), *errors,
                     _fmt(gap), _fmt(frac), str(case["case_key"].values.item()),
                     str(case["reason"].values.item())])
    for name in labels or []:
        table.add_column(name)
    for name in ("status", "wall time (s)", "steps", *extra, "final gap", "coupled fraction",
                 "key", "reason"):
        table.add_column(name, justify="right" if name not in ("status", "key", "reason") else "left")
    for row in rows:
        table.add_row(*row)
    return table


def _new_figure(**kwargs: Any) -> Figure:
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _label(var: xr.DataArray, name: str) -> str:
    units = var.attrs.get("units")
    return f"{name} [{units}]" if units and units != "1" else name


def plot_metrics(ds: xr.Dataset) -> Figure | None:
    """Final interface metrics against `factor`, one line per mode; None without a factor axis."""
    if "factor" not in ds.dims:
        return None
    metrics = [m for m in METRICS if m in ds]
    if not metrics:
        return None
    fig = _new_figure(figsize=(5.5, 3.2 * len(metrics)), layout="constrained")
    axes = fig.subplots(len(metrics), 1, squeeze=False)[:, 0]
    factor = ds["factor"].values
    others = [d for d in _study_dims(ds) if d != "factor"]
    for ax, name in zip(axes, metrics):
        var = ds[name]
        extra = [d for d in var.dims if d not in _study_dims(ds)]
        if extra:
            var = var.isel({d: 0 for d in extra})
        flat = var.stack(line=others) if others else var.expand_dims(line=[""])
        for k in range(flat.sizes["line"]):
            line = flat.isel(line=k)
            label = ", ".join(f"{d}={line[d].values.item()}" for d in others) or None
            ax.plot(factor, line.transpose("factor").values, marker="o", label=label)
        ax.set_xlabel("disconnect factor")
        ax.set_ylabel(_label(ds[name], name), fontsize=8)
        ax.set_title(textwrap.fill(ds[name].attrs.get("long_name", name), 70), fontsize=8)
        ax.grid(alpha=0.3)
        if others:
            ax.legend(fontsize=7)
    fig.suptitle(f"{ds.attrs.get('title', 'study')}: final interface metrics", fontsize=9)
    return fig


def plot_curves(ds: xr.Dataset, name: str) -> Figure | None:
    """`name` (a history or probe series) against time, every unique case overlaid."""
    if name not in ds or "time" not in ds[name].dims:
        return None
    var = ds[name]
    extra = [d for d in var.dims if d not in (*_study_dims(ds), "time")]
    if extra:
        var = var.isel({d: 0 for d in extra})
    fig = _new_figure(figsize=(6.5, 4.0), layout="constrained")
    ax = fig.subplots()
    t = ds["time"].values
    seen = set()
    for parts, case in _cases(ds, with_index=True):
        key = str(case["case_key"].values.item())
        if key in seen:
            continue
        seen.add(key)
        values = var.isel(parts.pop("_index"))
        label = ", ".join(f"{c}={v}" for c, v in parts.items())
        ax.plot(t, values.values, label=label, lw=1.2)
    ax.set_xlabel(_label(ds["time"], "time"))
    ax.set_ylabel(_label(ds[name], name), fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title(f"{ds.attrs.get('title', 'study')}: {name}", fontsize=9)
    return fig


def plot_error_vs_time(ds: xr.Dataset) -> Figure | None:
    """Each error measure against wall time (log-log), one line per method option, its
    points labelled by spacing; None when the dataset is not a verification study."""
    lines = convergence_lines(ds)
    if not lines:
        return None
    measures = list(lines[0].errors)
    fig = _new_figure(figsize=(6.0 * len(measures), 4.6), layout="constrained")
    axes = fig.subplots(1, len(measures), squeeze=False)[0]
    for ax, m in zip(axes, measures):
        for line in lines:
            ok = np.isfinite(line.errors[m]) & (line.errors[m] > 0)
            if not ok.any():
                continue
            label = f"{line.label}: p = {line.order[m]:.2f}, q = {line.cost[m]:.2f}"
            ax.loglog(line.wall_time[ok], line.errors[m][ok], marker="o", lw=1.2, label=label)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(m)
        ax.set_title(textwrap.fill(ds[m].attrs.get("long_name", m), 60), fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    fig.suptitle(f"{ds.attrs.get('title', 'study')}: error against run time "
                 "(p: order in spacing, q: error ~ time^-q)", fontsize=9)
    return fig


#: Measured value shown in a stability-map cell, per criterion: (variable, format).
_MAP_VALUES = {"energy": ("max_energy_error", ".1e"), "clumping": ("max_clumped_fraction", ".3f"),
               "eos_singularity": ("eos_limited", ".0f")}


def plot_stability_map(ds: xr.Dataset) -> Figure | None:
    """Cases (rows) against the stability criteria (columns): red where the case failed
    that criterion (with the time detected), green where it did not; the energy error,
    clumped fraction and EOS-limited count are written in their cells. None when the
    dataset has no classification."""
    if "classification" not in ds or "unstable_criterion" not in ds:
        return None
    rows = []
    for parts, case in _cases(ds):
        label = ", ".join(str(v) for v in parts.values())
        rows.append((label, case))
    fig = _new_figure(figsize=(1.6 * len(CRITERIA) + 3.0, 0.42 * len(rows) + 1.6),
                      layout="constrained")
    ax = fig.subplots()
    colours = np.zeros((len(rows), len(CRITERIA), 3))
    for r, (label, case) in enumerate(rows):
        failed = str(case["unstable_criterion"].values.item())
        status = str(case["status"].values.item())
        for c, criterion in enumerate(CRITERIA):
            bad = failed == criterion
            colours[r, c] = (0.85, 0.3, 0.3) if bad else (
                (0.55, 0.8, 0.55) if status in ("completed", "unstable") else (0.8, 0.8, 0.8))
            text = ""
            if criterion in _MAP_VALUES and _MAP_VALUES[criterion][0] in case:
                name, spec = _MAP_VALUES[criterion]
                value = float(case[name])
                text = format(value, spec) if np.isfinite(value) else ""
            if bad and "detected_time" in case:
                text += f"\nt={float(case['detected_time']):.3g}"
            ax.text(c, r, text.strip(), ha="center", va="center", fontsize=6)
    ax.imshow(colours, aspect="auto")
    ax.set_xticks(range(len(CRITERIA)), CRITERIA, rotation=30, ha="right", fontsize=7)
    ax.set_yticks(range(len(rows)), [label for label, _ in rows], fontsize=7)
    ax.set_title(f"{ds.attrs.get('title', 'study')}: stability map (red: failed)", fontsize=9)
    return fig


def write_report(ds: xr.Dataset, directory: str | Path) -> list[Path]:
    """Write every figure that applies (PNG) into `directory`; return their paths."""
    probes = [n for n in ds.data_vars if n.startswith("probe_")]
    return save_figures(directory, [("metrics_vs_factor", plot_metrics(ds)),
                                    ("error_vs_time", plot_error_vs_time(ds)),
                                    ("stability_map", plot_stability_map(ds)),
                                    *((f"{name}_vs_time", plot_curves(ds, name))
                                      for name in (*CURVES, *probes))])


def study_axes(ds: xr.Dataset) -> list[dict[str, Any]]:
    """The study's axes as its spec gives them (from the dataset's ``study`` attribute)."""
    return json.loads(ds.attrs.get("study", "{}")).get("axes", [])
