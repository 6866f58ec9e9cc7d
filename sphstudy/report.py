"""A study's report: a table of its cases and PNG figures from ``DIR/study.nc``.

* :func:`case_table` -- a rich table, one row per case: axis values, status, wall time,
  steps, final interface gap and coupled fraction.
* :func:`plot_metrics` -- final interface metrics against the factor axis, one line per
  mode (only when the study has a ``factor`` dimension).
* :func:`plot_curves` -- history and probe series against time, every case overlaid.
* :func:`write_report` -- both kinds of figure into the study directory.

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

__all__ = ["CURVES", "METRICS", "case_table", "plot_curves", "plot_metrics", "study_axes",
           "write_report"]

#: Final-time variables drawn against the factor.
METRICS = ("final_interface_gap", "final_com_separation", "final_interface_coupled_fraction")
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
    """One row per case: axis values, status, wall time, steps, final gap and coupled fraction."""
    table = Table(title=ds.attrs.get("title", "study"))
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
        rows.append([*(_fmt(v) for v in parts.values()), f"[{style}]{status}[/]",
                     _fmt(float(case["wall_time"])), _fmt(float(case["steps"])), _fmt(gap),
                     _fmt(frac), str(case["case_key"].values.item()),
                     str(case["reason"].values.item())])
    for name in labels or []:
        table.add_column(name)
    for name in ("status", "wall time (s)", "steps", "final gap", "coupled fraction", "key",
                 "reason"):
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


def write_report(ds: xr.Dataset, directory: str | Path) -> list[Path]:
    """Write the metric and curve PNGs into `directory`; return their paths."""
    directory = Path(directory)
    written = []
    fig = plot_metrics(ds)
    if fig is not None:
        path = directory / "metrics_vs_factor.png"
        fig.savefig(path, dpi=120)
        written.append(path)
    probes = [n for n in ds.data_vars if n.startswith("probe_")]
    for name in (*CURVES, *probes):
        fig = plot_curves(ds, name)
        if fig is not None:
            path = directory / f"{name}_vs_time.png"
            fig.savefig(path, dpi=120)
            written.append(path)
    return written


def study_axes(ds: xr.Dataset) -> list[dict[str, Any]]:
    """The study's axes as its spec gives them (from the dataset's ``study`` attribute)."""
    return json.loads(ds.attrs.get("study", "{}")).get("axes", [])
