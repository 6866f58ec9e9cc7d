"""A study's report: a table of its cases and PNG figures from ``DIR/study.nc``.

* :func:`case_table` -- a rich table, one row per case: axis values, status, wall time,
  steps, final interface gap and coupled fraction.
* :func:`plot_metrics` -- final interface metrics against the factor axis, one line per
  mode (only when the study has a ``factor`` dimension); a mode whose runs do not depend
  on the factor (welded, disconnected) is a labelled horizontal reference line.
* :func:`plot_curves` -- history and probe series against time, every distinct run.
* :func:`plot_error_vs_time` -- a verification study's errors against wall time, log-log,
  one line per method option, with the fitted order p written at each line's end
  (``convergence.py``).
* :func:`plot_stability_map` -- a stability study's cases against the criteria of
  ``stability.CRITERIA``: the failed one, and the measured values.
* :func:`write_report` -- every figure that applies into the study directory.

Every figure with several curves follows one rule (:class:`CurveStyles`): one panel per
named case (the ``case`` dimension, when it has more than one value), the colour by the
method (kernel, gradient correction and whatever other dimensions remain), the line style
by the smoothing length in spacings (``smoothing.h_inp``, h/dx) and the marker by the
resolution where the spacing is a curve of its own; a (colour, line style, marker) is
never shared by two curves of a panel, and the same method or h/dx looks the same in
every panel. One legend per figure explains the colours and styles.

Figures are :class:`matplotlib.figure.Figure` objects on an Agg canvas, never pyplot.
"""

from __future__ import annotations

import json
import math
import textwrap
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from rich.table import Table

from ..plotting import save_figures
from ..verify.convergence import RESOLUTION, convergence_lines, dim_parts, value_text
from ..verify.stability import CRITERIA

__all__ = ["CURVES", "METRICS", "PANEL_DIM", "STYLE_FIELDS", "CurveStyles", "case_table",
           "plot_curves", "plot_error_vs_time", "plot_metrics", "plot_stability_map",
           "study_axes", "write_report"]

#: Final-time variables drawn against the factor.
METRICS = ("final_interface_gap", "final_com_separation", "final_interface_coupled_fraction")
#: Per-case measures shown in the case table when the dataset has them.
TABLE_MEASURES = ("error_l1", "error_plateau", "max_energy_error", "closest_pair")
#: History variables drawn against time for every case.
CURVES = ("interface_gap", "com_separation", "interface_coupled_fraction")
#: The study dimension drawn as one panel per value (the named cases).
PANEL_DIM = "case"
#: Run-spec fields whose study dimensions are drawn as line styles (h in spacings).
STYLE_FIELDS = ("smoothing.h_inp",)
#: Shown instead of a style field's coordinate name in labels.
_STYLE_NAMES = {"smoothing.h_inp": "h/dx"}
_LINESTYLES = ("-", "--", ":", "-.", (0, (6, 1.5, 1, 1.5, 1, 1.5)), (0, (9, 2.5)),
               (0, (1, 3)), (0, (4, 1, 1, 1)))
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p", "h", "*", "d", "8", "H")
#: Artist ids (``set_gid``) of the order written at a curve's end and of a reference line's label.
CURVE_END, REFERENCE = "curve-end", "reference-label"
#: Colour of the legend's entries for line styles and markers (in no palette).
_KEY_COLOUR = "black"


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


def _field_dims(ds: xr.Dataset, fields: Iterable[str]) -> dict[str, str]:
    """Study dimension -> run-spec field, for the `fields` the study sweeps. A field's
    coordinate is its last name part, or the whole path with underscores where that
    clashes (``expand._dimension_names``); the study's axes, where the dataset records
    them, must list the field."""
    dims = set(_study_dims(ds))
    swept = {a.get("field") for a in study_axes(ds)}
    out: dict[str, str] = {}
    for f in fields:
        if swept and f not in swept:
            continue
        for name in (f.split(".")[-1], f.replace(".", "_")):
            if name in ds.coords and ds[name].ndim == 1 and ds[name].dims[0] in dims:
                out.setdefault(ds[name].dims[0], f)
    return out


class CurveStyles:
    """Panels, colours, line styles and markers for the curves of one figure.

    Each curve is a *point*: its index along the study dimensions that tell it from the
    others (a dimension left out is one the curve does not depend on, such as the factor
    of a welded run). The dimensions of more than one value take roles: `PANEL_DIM` makes
    the panels, the dimensions of `STYLE_FIELDS` the line style, `marker_dims` the marker
    and the rest (the method: kernel, gradient correction, ...) the colour, from tab10,
    or tab20 beyond ten. Styles are given to the combinations the points use, in
    coordinate order, the same in every panel. Beyond 20 colours or 8 line styles the
    overflow goes into the marker so that no two curves of a panel look alike; the
    legend then names every curve (:attr:`factorised` is False).
    """

    def __init__(self, ds: xr.Dataset, points: Sequence[dict[str, int]],
                 marker_dims: Iterable[str] = (), points_marked: bool = False):
        self.ds = ds
        used = [d for d in _study_dims(ds) if ds.sizes[d] > 1 and any(d in p for p in points)]
        styled = _field_dims(ds, STYLE_FIELDS)
        self.style_names = {d: _STYLE_NAMES.get(f, d) for d, f in styled.items()}
        marker_dims = set(marker_dims)
        self.panel_dims = [d for d in used if d == PANEL_DIM]
        self.style_dims = [d for d in used if d in styled and d not in self.panel_dims]
        self.marker_dims = [d for d in used if d in marker_dims
                            and d not in (*self.panel_dims, *self.style_dims)]
        self.colour_dims = [d for d in used if d not in
                            (*self.panel_dims, *self.style_dims, *self.marker_dims)]
        self.roles = {"panel": self.panel_dims, "colour": self.colour_dims,
                      "style": self.style_dims, "marker": self.marker_dims}
        self.combos = {role: sorted({self._combo(p, dims) for p in points})
                       for role, dims in self.roles.items()}
        self.points_marked = points_marked
        self.markers = (_MARKERS if points_marked or self.marker_dims
                        else (None, *_MARKERS))
        nc, ns, nm = (len(self.combos[r]) for r in ("colour", "style", "marker"))
        self.palette = list(colormaps["tab10" if nc <= 10 else "tab20"].colors)
        self._c_over = math.ceil(nc / len(self.palette))
        self._s_over = math.ceil(ns / len(_LINESTYLES))
        self.factorised = (self._c_over == 1 and self._s_over == 1
                           and nm <= len(self.markers))

    @staticmethod
    def _combo(point: dict[str, int], dims: Sequence[str]) -> tuple[int, ...]:
        return tuple(point.get(d, -1) for d in dims)  # -1: the curve spans that dimension

    def panel(self, point: dict[str, int]) -> int:
        """The panel of `point`: its position among the panel values used."""
        return self.combos["panel"].index(self._combo(point, self.panel_dims))

    def panel_title(self, k: int) -> str:
        return self._text(self.panel_dims, self.combos["panel"][k])

    @property
    def n_panels(self) -> int:
        return len(self.combos["panel"])

    def _index(self, role: str, point: dict[str, int]) -> int:
        return self.combos[role].index(self._combo(point, self.roles[role]))

    def style(self, point: dict[str, int]) -> dict[str, Any]:
        """color, linestyle and marker of `point`'s curve (keywords of ``Axes.plot``)."""
        c, s, m = (self._index(r, point) for r in ("colour", "style", "marker"))
        nm = len(self.combos["marker"])
        c_over, s_over = c // len(self.palette), s // len(_LINESTYLES)
        marker = self.markers[(m + nm * (c_over + self._c_over * s_over)) % len(self.markers)]
        return {"color": self.palette[c % len(self.palette)],
                "linestyle": _LINESTYLES[s % len(_LINESTYLES)], "marker": marker}

    def _name(self, dim: str, coord: str) -> str:
        return self.style_names.get(dim, coord) if coord == dim else coord

    def _text(self, dims: Sequence[str], combo: Sequence[int]) -> str:
        parts = [f"{self._name(d, c)}={v}" for d, i in zip(dims, combo) if i >= 0
                 for c, v in dim_parts(self.ds, d, i)]
        return ", ".join(parts)

    def label(self, point: dict[str, int]) -> str:
        """The curve's own label, without its panel's (case) part."""
        dims = [*self.colour_dims, *self.style_dims, *self.marker_dims]
        return self._text(dims, self._combo(point, dims)) or "all"

    def legend_handles(self, curves: Iterable[tuple[dict[str, int], dict[str, Any]]] = ()
                       ) -> list[Line2D]:
        """Legend entries: one per colour, line style and marker used when
        :attr:`factorised`; otherwise one per curve of `curves` ((point, plot keywords)
        pairs, as drawn), its label without the panel's part. Empty for a single curve."""
        if not self.factorised:
            seen: dict[str, Line2D] = {}
            for point, kw in curves:
                label = self.label(point)
                seen.setdefault(label, Line2D([], [], label=label, **kw))
            return list(seen.values()) if len(seen) > 1 else []
        handles = []
        base_marker = self.markers[0]
        for k, combo in enumerate(self.combos["colour"]):
            if self.colour_dims:
                handles.append(Line2D([], [], color=self.palette[k], linestyle="-",
                                      marker=base_marker,
                                      label=self._text(self.colour_dims, combo) or "other"))
        for k, combo in enumerate(self.combos["style"]):
            if self.style_dims:
                handles.append(Line2D([], [], color=_KEY_COLOUR, linestyle=_LINESTYLES[k],
                                      label=self._text(self.style_dims, combo)))
        for k, combo in enumerate(self.combos["marker"]):
            if self.marker_dims:
                handles.append(Line2D([], [], color=_KEY_COLOUR, linestyle="none",
                                      marker=self.markers[k],
                                      label=self._text(self.marker_dims, combo)))
        return handles


def _figure_legend(fig: Figure, handles: list[Line2D]) -> None:
    if handles:
        fig.legend(handles=handles, loc="outside right center", fontsize=7,
                   ncols=1 if len(handles) <= 24 else 2)


def _select(var: xr.DataArray, ds: xr.Dataset) -> xr.DataArray:
    """`var` at the first index of every dimension that is neither the study's nor time."""
    extra = [d for d in var.dims if d not in (*_study_dims(ds), "time")]
    return var.isel({d: 0 for d in extra}) if extra else var


def _case_keys(ds: xr.Dataset) -> np.ndarray:
    dims = _study_dims(ds)
    if "case_key" in ds:
        return np.asarray(ds["case_key"].transpose(*dims).values).astype(str)
    return np.arange(int(np.prod([ds.sizes[d] for d in dims]))).reshape(
        [ds.sizes[d] for d in dims]).astype(str)


def _distinct_runs(ds: xr.Dataset) -> list[tuple[dict[str, int], dict[str, int]]]:
    """(point, index) per distinct run (case key), in the grid order of its first case.
    A case's point is its index without the dimensions along which the run stays the
    same (the factor of a welded run; the panel dimension is always kept); of the cases
    that share a run, the one with the fewest dimensions names it (partial at factor 1
    is the disconnected run, drawn as "disconnected")."""
    dims = _study_dims(ds)
    keys = _case_keys(ds)
    best: dict[str, tuple[dict[str, int], dict[str, int]]] = {}
    for index in np.ndindex(*keys.shape):
        key = keys[index]
        point = {}
        for axis, d in enumerate(dims):
            row = list(index)
            row[axis] = slice(None)
            if d == PANEL_DIM or keys.shape[axis] == 1 or not np.all(keys[tuple(row)] == key):
                point[d] = int(index[axis])
        if key not in best or len(point) < len(best[key][0]):
            best[key] = (point, dict(zip(dims, (int(i) for i in index))))
    return list(best.values())


def _panel_grid(fig: Figure, n: int, ncols: int) -> list[Axes]:
    """`n` axes in rows of `ncols`, the unused cells of the last row removed."""
    nrows = math.ceil(n / ncols)
    axes = list(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.remove()
    return axes[:n]


def _spread_labels(ax: Axes, gap_pt: float = 7.5) -> None:
    """Move the `ax` annotations written at curve ends (offset in points) apart vertically
    so that no two overlap, each staying as near its point as the others allow."""
    notes = [a for a in ax.texts if a.get_gid() == CURVE_END]
    if len(notes) < 2:
        return
    ax.autoscale_view()
    height = ax.get_position().height * ax.figure.get_figheight() * 72.0  # points
    to_axes = ax.transAxes.inverted()
    ys = [to_axes.transform(ax.transData.transform(a.xy))[1] * height for a in notes]
    order = np.argsort(ys)
    placed = np.array(ys, float)[order]
    for _ in range(len(placed)):  # push up, then centre each cluster on its points
        for k in range(1, len(placed)):
            placed[k] = max(placed[k], placed[k - 1] + gap_pt)
        shift = (placed - np.array(ys, float)[order]).mean()
        placed -= shift
        if np.all(np.diff(placed) >= gap_pt - 1e-9):
            break
    for k, i in enumerate(order):
        notes[i].xyann = (notes[i].xyann[0], placed[k] - ys[i])


def plot_metrics(ds: xr.Dataset) -> Figure | None:
    """Final interface metrics against `factor` (a row per metric, a column per named
    case), one line per mode. A mode whose runs are the same at every factor (welded,
    disconnected: one case key along the factor) is a horizontal reference line across
    the panel, labelled at its left end, without markers. None without a factor axis."""
    if "factor" not in ds.dims:
        return None
    metrics = [m for m in METRICS if m in ds]
    if not metrics:
        return None
    dims = _study_dims(ds)
    others = [d for d in dims if d != "factor"]
    keys = _case_keys(ds)
    f_axis = dims.index("factor")
    points, constant = [], []
    for index in np.ndindex(*(ds.sizes[d] for d in others)):
        point = dict(zip(others, (int(i) for i in index)))
        row = tuple(slice(None) if d == "factor" else point[d] for d in dims)
        points.append(point)
        constant.append(bool(np.all(keys[row] == keys[row][0])) and keys.shape[f_axis] > 1)
    styles = CurveStyles(ds, points, points_marked=True)
    ncols = styles.n_panels
    fig = _new_figure(figsize=(5.0 * ncols + 2.4, 3.2 * len(metrics)), layout="constrained")
    grid = fig.subplots(len(metrics), ncols, squeeze=False)
    factor = ds["factor"].values
    drawn: list[tuple[dict[str, int], dict[str, Any]]] = []
    for r, name in enumerate(metrics):
        var = _select(ds[name], ds)
        for point, flat in zip(points, constant):
            ax = grid[r, styles.panel(point)]
            values = np.asarray(var.isel(point).transpose("factor").values, float)
            kw = styles.style(point)
            label = styles.label(point)
            if flat:
                if not np.isfinite(values[0]):
                    continue
                kw = {**kw, "marker": None, "linestyle": kw["linestyle"] if styles.style_dims
                      else "--"}
                label = f"{label} (every factor)"
                ax.axhline(values[0], lw=1.3, label=label, **kw)
                note = ax.annotate(label, xy=(0.01, values[0]), xycoords=ax.get_yaxis_transform(),
                                   xytext=(0, 2), textcoords="offset points", va="bottom",
                                   fontsize=6.5, color=kw["color"])
                note.set_gid(REFERENCE)
            else:
                ax.plot(factor, values, lw=1.3, label=label, **kw)
            if r == 0:
                drawn.append((point, kw))
    for r, name in enumerate(metrics):
        for k in range(ncols):
            ax = grid[r, k]
            ax.autoscale_view()
            for note in ax.texts:  # below a reference line near the top of the panel
                if note.get_gid() == REFERENCE:
                    y = ax.transData.transform((ax.get_xlim()[0], note.xy[1]))
                    if ax.transAxes.inverted().transform(y)[1] > 0.8:
                        note.xyann = (0, -2)
                        note.set_va("top")
            ax.set_xlabel("disconnect factor")
            ax.set_ylabel(_label(ds[name], name), fontsize=8)
            title = textwrap.fill(ds[name].attrs.get("long_name", name), 60)
            if styles.panel_dims:
                title = f"{styles.panel_title(k)}\n{title}"
            ax.set_title(title, fontsize=8)
            ax.grid(alpha=0.3)
    # every line its own entry: a reference line's style differs from its colour's curves
    entries: dict[str, Line2D] = {}
    for point, kw in drawn:
        label = styles.label(point) + (" (every factor)" if kw["marker"] is None else "")
        entries.setdefault(label, Line2D([], [], label=label, **kw))
    _figure_legend(fig, list(entries.values()) if len(entries) > 1 else [])
    fig.suptitle(f"{ds.attrs.get('title', 'study')}: final interface metrics", fontsize=9)
    return fig


def plot_curves(ds: xr.Dataset, name: str) -> Figure | None:
    """`name` (a history or probe series) against time, one curve per distinct run, a
    panel per named case; the resolution (spacing), where swept, is the marker."""
    if name not in ds or "time" not in ds[name].dims:
        return None
    var = _select(ds[name], ds)
    runs = _distinct_runs(ds)
    styles = CurveStyles(ds, [p for p, _ in runs], marker_dims=(RESOLUTION,))
    n = styles.n_panels
    ncols = min(n, 3)
    fig = _new_figure(figsize=(5.2 * ncols + 2.6, 3.6 * math.ceil(n / ncols)),
                      layout="constrained")
    axes = _panel_grid(fig, n, ncols)
    t = ds["time"].values
    every = max(1, len(t) // 10)
    drawn = []
    for point, index in runs:
        ax = axes[styles.panel(point)]
        kw = styles.style(point)
        values = np.asarray(var.isel(index).values, float)
        ax.plot(t, values, lw=1.2, markevery=every, markersize=4, label=styles.label(point),
                **kw)
        drawn.append((point, kw))
    for k, ax in enumerate(axes):
        ax.set_xlabel(_label(ds["time"], "time"))
        ax.set_ylabel(_label(ds[name], name), fontsize=8)
        ax.grid(alpha=0.3)
        if styles.panel_dims:
            ax.set_title(styles.panel_title(k), fontsize=8)
    _figure_legend(fig, styles.legend_handles(drawn))
    fig.suptitle(f"{ds.attrs.get('title', 'study')}: {name}", fontsize=9)
    return fig


def plot_error_vs_time(ds: xr.Dataset) -> Figure | None:
    """Each error measure (a column) against wall time, log-log, a row per named case,
    one line per method option with a point per spacing; the order p of the line
    (error ~ spacing^p) is written at its finest point. None when the dataset is not a
    verification study."""
    lines = convergence_lines(ds)
    if not lines:
        return None
    measures = list(lines[0].errors)
    styles = CurveStyles(ds, [line.at for line in lines], points_marked=True)
    nrows = styles.n_panels
    fig = _new_figure(figsize=(5.6 * len(measures) + 2.8, 3.9 * nrows + 0.4),
                      layout="constrained")
    grid = fig.subplots(nrows, len(measures), squeeze=False)
    drawn = []
    for col, m in enumerate(measures):
        for line in lines:
            ax = grid[styles.panel(line.at), col]
            ok = np.isfinite(line.errors[m]) & (line.errors[m] > 0) & np.isfinite(line.wall_time)
            if not ok.any():
                continue
            kw = styles.style(line.at)
            x, y = line.wall_time[ok], line.errors[m][ok]
            ax.loglog(x, y, lw=1.2, markersize=4.5, label=styles.label(line.at), **kw)
            end = int(np.argmin(line.spacing[ok]))  # the finest resolution
            p = line.order[m]
            note = ax.annotate(f"p = {p:.2f}" if np.isfinite(p) else "p = —",
                               xy=(x[end], y[end]), xytext=(5, 0), textcoords="offset points",
                               va="center", fontsize=6.5, color=kw["color"])
            note.set_gid(CURVE_END)
            drawn.append((line.at, kw))
        for k in range(nrows):
            ax = grid[k, col]
            ax.set_xlabel("wall time [s]")
            ax.set_ylabel(m)
            title = textwrap.fill(ds[m].attrs.get("long_name", m), 60)
            if styles.panel_dims:
                title = f"{styles.panel_title(k)}\n{title}"
            ax.set_title(title, fontsize=8)
            ax.grid(alpha=0.3, which="both")
            ax.margins(x=0.12)
            _spread_labels(ax)
    _figure_legend(fig, styles.legend_handles(drawn))
    fig.suptitle(f"{ds.attrs.get('title', 'study')}: error against run time\n(a point per "
                 "spacing; p: order in spacing, error ~ spacing^p)", fontsize=9)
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
        label = ", ".join(f"{c} {value_text(v)}" if isinstance(v, (bool, np.bool_))
                          else value_text(v) for c, v in parts.items())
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
