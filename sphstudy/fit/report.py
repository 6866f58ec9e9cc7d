"""A fit's report from ``DIR/fit.nc``: ``report.md`` and its PNG figures.

* :func:`plot_objective` -- the objective against the parameter (one parameter: every
  fit's evaluations; two: one panel per fit, coloured by objective), optima marked.
* :func:`plot_best_fit` -- the best fit's series against the reference, one panel per fit.
* :func:`plot_calibration` -- with reference axes: the optimum against the first
  reference coordinate, the uncertainty as error bars, and the misfit there.
* :func:`write_report` -- all of them and ``report.md`` into the fit directory.

Figures are built on an Agg canvas (``sphstudy.plotting``), never through pyplot.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from ..io.atomic import write_text
from ..plotting import axis_label, new_figure, save_figures, time_scale

__all__ = ["plot_best_fit", "plot_calibration", "plot_objective", "write_report"]

#: Most fits drawn in panels (the rest are in the report's table; the figure says so).
MAX_PANELS = 12


def _fit_dims(ds: xr.Dataset) -> list[str]:
    return list(ds["objective_at_optimum"].dims)


def _fits(ds: xr.Dataset) -> list[tuple[str, xr.Dataset]]:
    """(label, selection) of every fit, in reference-axis order."""
    dims = _fit_dims(ds)
    out = []
    for index in np.ndindex(*[ds.sizes[d] for d in dims]):
        sel = ds.isel(dict(zip(dims, index)))
        coords = [c for c in ds.coords if ds[c].dims and set(ds[c].dims) <= set(dims)]
        out.append((", ".join(f"{c}={sel[c].values.item():.6g}"
                              if isinstance(sel[c].values.item(), float)
                              else f"{c}={sel[c].values.item()}" for c in coords), sel))
    return out


def _panels(total: int) -> tuple[Figure, list[Any]]:
    n = min(total, MAX_PANELS)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig = new_figure(figsize=(4.2 * cols, 3.4 * rows))
    if total > n:
        fig.suptitle(f"the first {n} of {total} fits (all of them in report.md)", fontsize=9)
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, list(axes[:n])


def plot_objective(ds: xr.Dataset) -> Figure:
    """The objective of every evaluation against the parameters, each optimum marked."""
    fits = _fits(ds)
    fields = [str(p) for p in ds["parameter"].values]
    values = ds["value"].values
    if len(fields) == 1:
        fig = new_figure(figsize=(6.4, 4.2))
        ax = fig.subplots()
        order = np.argsort(values[:, 0])
        for k, (label, sel) in enumerate(fits):
            colour = f"C{k % 10}"
            obj = sel["objective"].values
            ax.plot(values[order, 0], obj[order], "o-", ms=3, lw=0.8, color=colour,
                    label=label or None)
            ax.plot(sel["optimum"].values[0], sel["objective_at_optimum"].values, "*",
                    ms=12, color=colour, mec="k")
        objectives = ds["objective"].values
        positive = objectives[objectives > 0]
        if np.nanmin(objectives) > 0:
            ax.set_yscale("log")
        elif positive.size:  # a misfit of 0 (the reference's own run) stays on the axis
            ax.set_yscale("symlog", linthresh=float(positive.min()))
        ax.set_xlabel(fields[0])
        ax.set_ylabel(axis_label(ds["objective"], "objective"))
        if any(label for label, _ in fits):
            ax.legend(fontsize=7)
        return fig
    fig, axes = _panels(len(fits))
    for ax, (label, sel) in zip(axes, fits):
        obj = sel["objective"].values
        finite = np.isfinite(obj) & (obj > 0)
        points = ax.scatter(values[finite, 0], values[finite, 1], c=np.log10(obj[finite]),
                            s=14, cmap="viridis")
        ax.plot(*sel["optimum"].values, "*", ms=14, color="red", mec="k")
        ax.set_xlabel(fields[0])
        ax.set_ylabel(fields[1])
        ax.set_title(label or "fit", fontsize=8)
        fig.colorbar(points, ax=ax, label="log10 objective")
    return fig


def plot_best_fit(ds: xr.Dataset) -> Figure:
    """The reference and the best fit against time, one panel per fit."""
    fits = _fits(ds)
    fig, axes = _panels(len(fits))
    factor, tlabel = time_scale(str(ds["sample_time"].attrs.get("units", "s")))
    for ax, (label, sel) in zip(axes, fits):
        t = sel["sample_time"].values * factor
        inside = sel["in_window"].values.astype(bool)
        ax.plot(t, sel["reference"].values, ".", ms=3, color="0.4", label="reference")
        ax.plot(t, sel["best_fit"].values, "-", lw=1.2, color="C3", label="best fit")
        if inside.any() and not inside[np.isfinite(t)].all():
            ax.axvspan(np.nanmin(t[inside]), np.nanmax(t[inside]), color="C0", alpha=0.08,
                       label="window")
        ax.set_xlabel(f"time ({tlabel})")
        ax.set_ylabel(axis_label(ds["reference"], "reference"), fontsize=7)
        ax.set_title(label or "best fit", fontsize=8)
        ax.legend(fontsize=7)
    return fig


def plot_calibration(ds: xr.Dataset) -> Figure | None:
    """Optimum (error bars: uncertainty) and misfit against the first reference axis;
    None without reference axes."""
    dims = _fit_dims(ds)
    if not dims:
        return None
    first, rest = dims[0], dims[1:]
    coord = next((c for c in ds.coords if ds[c].dims == (first,)), first)
    x = ds[coord].values
    fields = [str(p) for p in ds["parameter"].values]
    fig = new_figure(figsize=(5.6, 2.8 * (len(fields) + 1)))
    axes = fig.subplots(len(fields) + 1, 1, sharex=True)
    others = list(np.ndindex(*[ds.sizes[d] for d in rest]))
    for index in others:
        sel = ds.isel(dict(zip(rest, index)))
        label = ", ".join(f"{d}={sel[d].values.item()}" for d in rest if d in sel.coords) or None
        for k, f in enumerate(fields):
            axes[k].errorbar(x, sel["optimum"].values[:, k], yerr=sel["uncertainty"].values[:, k],
                             fmt="o-", ms=4, capsize=3, label=label)
            axes[k].set_ylabel(f"best {f}", fontsize=8)
        axes[-1].plot(x, sel["objective_at_optimum"].values, "s-", ms=4, label=label)
    axes[-1].set_ylabel(axis_label(ds["objective_at_optimum"], "misfit"), fontsize=8)
    axes[-1].set_xlabel(f"reference {ds[coord].attrs.get('field', coord)}")
    if rest:
        axes[0].legend(fontsize=7)
    return fig


def _number(value: Any) -> str:
    value = float(value)
    return "nan" if not np.isfinite(value) else f"{value:.6g}"


def _markdown(ds: xr.Dataset, figures: list[Path]) -> str:
    spec = json.loads(ds.attrs["fit"])
    fields = [str(p) for p in ds["parameter"].values]
    ref = spec["reference"]
    if ref.get("file"):
        reference = f"the file `{ref['file']}` ({ref['value']['name']} against {ref['time']['name']})"
    elif ref.get("axes"):
        reference = f"reference runs over {', '.join(a['field'] for a in ref['axes'])}"
    else:
        reference = "a reference run"
    bounds = ", ".join(f"`{p['field']}` in [{p['bounds'][0]:g}, {p['bounds'][1]:g}]"
                       for p in spec["parameters"])
    lines = [f"# {ds.attrs['title']}", "",
             f"Fitted {bounds} to {reference}.", "",
             f"- objective: {ds.attrs['objective']}; window: {ds.attrs['window']}",
             f"- search: {ds.attrs['optimiser']}",
             f"- evaluations: {ds.sizes['evaluation']} ("
             + ", ".join(f"{n} {s}" for s, n in zip(*np.unique(ds['status'].values,
                                                             return_counts=True))) + ")",
             "", "| fit | " + " | ".join(f"{f} (± uncertainty)" for f in fields)
             + " | objective | bracket | evaluations | converged |",
             "|---|" + "---|" * (len(fields) + 4)]
    for label, sel in _fits(ds):
        best = " | ".join(f"{_number(v)} ± {_number(u)}" for v, u in
                          zip(sel["optimum"].values, sel["uncertainty"].values))
        bracket = "; ".join(f"[{_number(a)}, {_number(b)}]" for a, b in sel["bracket"].values)
        lines.append(f"| {label or 'the fit'} | {best} | {_number(sel['objective_at_optimum'])} "
                     f"| {bracket} | {int(sel['evaluations_requested'])} "
                     f"| {bool(sel['converged'])} |")
    measures = [n.removeprefix("best_") for n in ds.data_vars
                if n.startswith("best_") and n != "best_fit"]
    if measures:
        lines += ["", "| fit | measure | best fit | reference |", "|---|---|---|---|"]
        for label, sel in _fits(ds):
            for m in measures:
                units = ds[f"best_{m}"].attrs.get("units", "")
                lines.append(f"| {label or 'the fit'} | {m} ({units}) | "
                             f"{_number(sel[f'best_{m}'])} | {_number(sel[f'reference_{m}'])} |")
    lines += ["", f"Uncertainty: {ds.attrs['uncertainty']}.", ""]
    lines += [f"![{path.stem.replace('_', ' ')}]({path.name})" for path in figures]
    return "\n".join(lines) + "\n"


def write_report(ds: xr.Dataset, directory: str | Path) -> list[Path]:
    """Write the figures (PNG) and ``report.md`` into `directory`; return their paths."""
    directory = Path(directory)
    figures = save_figures(directory, [("objective_vs_parameter", plot_objective(ds)),
                                       ("best_fit_vs_reference", plot_best_fit(ds)),
                                       ("calibration", plot_calibration(ds))])
    report = directory / "report.md"
    write_text(report, _markdown(ds, figures))
    return [report, *figures]
