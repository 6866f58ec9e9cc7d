"""Figures of a result file: particle snapshots and history curves.

Everything draws on :class:`matplotlib.figure.Figure` objects built directly (Agg
canvas), never through ``pyplot``, so no global figure state survives a call.

* :func:`plot_snapshots` -- one panel per snapshot time, particles as filled discs sized
  to the particle lattice, coloured by ``region``, ``group`` or a dumped variable; a 3D
  result as a slice (a slab about an axis-aligned plane, default z = 0) or a projection
  along an axis; an axisymmetric (r-z) result mirrored about its axis.
* :func:`plot_history` -- history variables against time.
* :func:`plot_result` -- open a result file and write both figures beside it (or into a
  folder); this is what ``sphstudy plot`` calls.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .io.atomic import write_with
from .io.export import per_particle_variables
from .variables import mirror_sign

__all__ = ["parse_slice", "plot_history", "plot_result", "plot_snapshots", "view_suffix"]

#: Default history curves.
DEFAULT_HISTORY = ("kinetic_energy", "internal_energy", "total_energy")
#: At most this many snapshot panels when no times are asked for.
MAX_PANELS = 6
#: Colour of particles in no group (group index -1).
NO_GROUP_COLOUR = "#b4b4b4"
#: Disc diameter as a multiple of the lattice spacing (over sqrt 2, so a square lattice looks solid).
DISC_SCALE = 1.45
_CATEGORICAL = ("region", "group")
_PALETTE = [c for i, c in enumerate(colormaps["tab10"].colors) if i != 7]  # tab10 without grey
_SNAPSHOT_COORDS = {"position", "velocity"}


# --------------------------------------------------------------------------- helpers


def save_figures(directory: str | Path, figures: Sequence[tuple[str, Figure | None]]) -> list[Path]:
    """Write each named figure that is not None to ``directory/<name>.png``; the paths."""
    written = []
    for name, fig in figures:
        if fig is not None:
            path = Path(directory) / f"{name}.png"
            save_figure(fig, path, dpi=120)
            written.append(path)
    return written


def save_figure(fig: Figure, path: Path, **kwargs: Any) -> None:
    """Write `fig` to `path` atomically, in the format its suffix names."""
    write_with(path, lambda tmp: fig.savefig(tmp, format=path.suffix.lstrip("."), **kwargs))


def new_figure(**kwargs: Any) -> Figure:
    fig = Figure(layout="constrained", **kwargs)
    FigureCanvasAgg(fig)
    return fig


def _group(tree: Any, name: str) -> xr.Dataset:
    """The dataset of group `name` of a DataTree (an empty one when the group is absent)."""
    try:
        node = tree[name]
    except KeyError:
        return xr.Dataset()
    return node.to_dataset() if hasattr(node, "to_dataset") else node


def _root_attrs(tree: Any) -> dict[str, Any]:
    return dict(getattr(tree, "attrs", {}) or {})


def _suptitle(tree: Any) -> str:
    attrs = _root_attrs(tree)
    title = str(attrs.get("title", "") or "")
    status = str(attrs.get("status", "") or "")
    if status and status != "completed":
        reason = str(attrs.get("reason", "") or "")
        extra = f"{status}: {reason}" if reason else status
        title = f"{title}\n({extra})" if title else f"({extra})"
    return textwrap.fill(title, 110, replace_whitespace=False) if "\n" not in title else title


def _fmt_number(value: float) -> str:
    """At least one decimal, more only where they matter: 20.0, 40.0 (for 40.0123), 1.25."""
    for decimals in range(1, 6):
        if abs(value - round(value, decimals)) <= 5e-4 * max(abs(value), 1.0):
            break
    return f"{value:.{decimals}f}"


def time_scale(units: str) -> tuple[float, str]:
    """(factor, label) to show times in microseconds when they are in seconds."""
    if units.strip() == "s":
        return 1e6, "us"
    return 1.0, units.strip()


def _time_label(t: float, units: str) -> str:
    factor, label = time_scale(units)
    text = f"t = {_fmt_number(t * factor)}"
    return f"{text} {label}" if label else text


def _units_text(var: xr.DataArray) -> str:
    units = str(var.attrs.get("units", "") or "")
    return "" if units in ("", "1") else units


def axis_label(var: xr.DataArray, name: str, width: int = 40) -> str:
    """`long_name (units)`, wrapped to `width` characters."""
    text = str(var.attrs.get("long_name", "") or name)
    units = _units_text(var)
    if units:  # no-break spaces keep "dyn cm-2" on one line
        text = f"{text} ({units.replace(' ', chr(0xA0))})"
    return textwrap.fill(text, width)


def _names(var: xr.DataArray) -> list[str]:
    meanings = str(var.attrs.get("flag_meanings", "") or "")
    return meanings.split()


def _categories(var: xr.DataArray) -> list[tuple[int, str, Any]]:
    """[(flag value, name, colour)] for a region/group variable, in legend order."""
    names = _names(var)
    values = var.attrs.get("flag_values")
    values = list(range(len(names))) if values is None else [int(v) for v in np.atleast_1d(values)]
    if len(values) != len(names):
        values = list(range(len(names)))
    present = {int(v) for v in np.unique(np.asarray(var.values))}
    out = [(v, n, _PALETTE[i % len(_PALETTE)]) for i, (v, n) in enumerate(zip(values, names))]
    known = {v for v, _, _ in out}
    for v in sorted(present - known):  # -1 (no group) or values without a name
        if v == -1 and var.name == "group":
            out.append((v, "no group", NO_GROUP_COLOUR))
        else:
            out.append((v, f"{var.name} {v}", NO_GROUP_COLOUR if v < 0 else _PALETTE[v % len(_PALETTE)]))
    return [item for item in out if item[0] in present]


def _spacing(tree: Any, positions: np.ndarray) -> float:
    """Lattice spacing: the root attribute `spacing`, else the median nearest-neighbour distance."""
    spacing = _root_attrs(tree).get("spacing")
    try:
        spacing = float(spacing)
    except (TypeError, ValueError):
        spacing = float("nan")
    if math.isfinite(spacing) and spacing > 0:
        return spacing
    pts = positions[np.all(np.isfinite(positions), axis=1)]
    if len(pts) < 2:
        return 1.0
    rng = np.random.default_rng(0)
    sample = pts[rng.choice(len(pts), size=min(len(pts), 400), replace=False)]
    nearest = []
    for p in sample:
        d = np.sqrt(((pts - p) ** 2).sum(axis=1))
        d = d[d > 0]
        if len(d):
            nearest.append(d.min())
    return float(np.median(nearest)) if nearest else 1.0


def _pick_times(snap_times: np.ndarray, times: Sequence[float] | float | None) -> list[int]:
    """Snapshot indexes: nearest to each of `times` (in order, repeats dropped), or up to
    MAX_PANELS spread evenly over all snapshots (first and last included)."""
    n = len(snap_times)
    if times is None:
        if n <= MAX_PANELS:
            return list(range(n))
        return sorted({int(round(i)) for i in np.linspace(0, n - 1, MAX_PANELS)})
    if np.isscalar(times):
        times = [times]  # type: ignore[list-item]
    picked: list[int] = []
    for t in times:  # type: ignore[union-attr]
        index = int(np.argmin(np.abs(snap_times - float(t))))
        if index not in picked:
            picked.append(index)
    return picked


def _grid(n: int, aspect: float) -> tuple[int, int]:
    """(rows, cols) for `n` panels of width/height `aspect`, aiming at a landscape figure."""
    best = None
    for cols in range(1, n + 1):
        rows = math.ceil(n / cols)
        if rows * cols - n >= cols:
            continue
        ratio = cols * aspect / rows
        score = abs(math.log(ratio / 1.6)) + 0.05 * (rows * cols - n)
        if best is None or score < best[0]:
            best = (score, rows, cols)
    return best[1], best[2]


def _component_values(snaps: xr.Dataset, name: str, component: Any) -> tuple[xr.DataArray, str | None]:
    """The (time, particle) field of `name`, reduced to one `component` if it has one more dim."""
    var = snaps[name]
    extra = [d for d in var.dims if d not in ("time", "particle")]
    if not extra:
        if component is not None:
            raise ValueError(f"variable {name!r} is a scalar; it takes no component (got {component!r})")
        return var, None
    if len(extra) > 1:
        raise ValueError(f"variable {name!r} has dims {var.dims}; cannot colour by it")
    dim = extra[0]
    labels = [str(v) for v in snaps[dim].values] if dim in snaps.coords else [str(i) for i in range(var.sizes[dim])]
    if component is None:
        index = 0
    elif str(component) in labels:
        index = labels.index(str(component))
    elif isinstance(component, (int, np.integer)) and 0 <= int(component) < len(labels):
        index = int(component)
    else:
        raise ValueError(f"variable {name!r} has no component {component!r}; "
                         f"available {dim} components: {', '.join(labels)}")
    return var.isel({dim: index}, drop=True), labels[index]


def _axisymmetric(tree: Any) -> bool:
    """Whether the result is an r-z run (root attribute ``geometry``; missing: cartesian)."""
    return str(_root_attrs(tree).get("geometry", "cartesian")) == "axisymmetric"


# --------------------------------------------------------------------------- snapshots

#: The three axes of a 3D result, in order; a view along one shows the other two in this order.
AXES_3D = ("x", "y", "z")
#: Default slab thickness of a 3D slice, in lattice spacings. A whole number would put the
#: slab's faces on lattice layers when the plane passes midway between two (z = 0 in the
#: scenes, whose lattice points sit at (k + 1/2) spacings), where the smallest outward
#: motion takes both layers out of the slice; 1.5 spacings show one layer when the plane
#: passes through a layer, the two coinciding layers either side when it falls midway,
#: and leave a quarter spacing between each face and the nearest layer.
SLICE_SPACINGS = 1.5
#: The default view of a 3D result: a slice through the plane z = 0.
DEFAULT_SLICE = ("z", 0.0)


def parse_slice(text: str) -> tuple[str, float]:
    """``"z=0"`` -> ``("z", 0.0)``: an axis-aligned plane as AXIS=OFFSET (axis x, y or z;
    offset a finite number in the result's length unit). A ValueError says what is wrong."""
    axis, sep, value = str(text).partition("=")
    axis, value = axis.strip().lower(), value.strip()
    if not sep or not axis or not value:
        raise ValueError(f"expected AXIS=OFFSET such as z=0, got {text!r}")
    if axis not in AXES_3D:
        raise ValueError(f"axis {axis!r} is not one of {', '.join(AXES_3D)} (in {text!r})")
    try:
        offset = float(value)
    except ValueError:
        raise ValueError(f"offset {value!r} is not a number (in {text!r})") from None
    if not math.isfinite(offset):
        raise ValueError(f"offset {value!r} is not a finite number (in {text!r})")
    return axis, offset


def _view_axis(axis: Any, what: str) -> str:
    name = str(axis).strip().lower()
    if name not in AXES_3D:
        raise ValueError(f"{what} axis {axis!r} is not one of {', '.join(AXES_3D)}")
    return name


def _check_view(ndim: int, slice_at: Any, thickness: float | None,
                projection: str | None) -> tuple[str, tuple[str, float] | None, str | None]:
    """("flat" | "slice" | "projection", (axis, offset) of a slice, axis of a projection)."""
    asked = slice_at is not None or projection is not None or thickness is not None
    if ndim != 3:
        if asked:
            raise ValueError(f"a slice or projection needs a 3D result; this result is {ndim}D")
        return "flat", None, None
    if slice_at is not None and projection is not None:
        raise ValueError("give a slice or a projection, not both")
    if thickness is not None:
        if projection is not None:
            raise ValueError("a thickness applies to a slice, not to a projection")
        if not (isinstance(thickness, (int, float, np.number)) and math.isfinite(thickness)
                and thickness > 0):
            raise ValueError(f"the slice thickness must be a positive number, got {thickness!r}")
    if projection is not None:
        return "projection", None, _view_axis(projection, "projection")
    if slice_at is None:
        return "slice", DEFAULT_SLICE, None
    if isinstance(slice_at, str):
        return "slice", parse_slice(slice_at), None
    try:
        axis, offset = slice_at
        offset = float(offset)
    except (TypeError, ValueError):
        raise ValueError(f"a slice is (axis, offset) or 'AXIS=OFFSET', got {slice_at!r}") from None
    if not math.isfinite(offset):
        raise ValueError(f"the slice offset must be finite, got {offset!r}")
    return "slice", (_view_axis(axis, "slice"), offset), None


def _length(value: float, units: str) -> str:
    text = f"{value:.3g}"
    return f"{text} {units}" if units else text


def view_suffix(slice_at: Any = None, projection: str | None = None) -> str:
    """The file-name part that names an explicitly asked 3D view: ``_slice_z0``,
    ``_slice_x-0.15``, ``_projection_z``; ``""`` for the default view."""
    if projection is not None:
        return f"_projection_{_view_axis(projection, 'projection')}"
    if slice_at is None:
        return ""
    axis, offset = parse_slice(slice_at) if isinstance(slice_at, str) else slice_at
    return f"_slice_{_view_axis(axis, 'slice')}{float(offset):g}"


def plot_snapshots(tree: Any, color: str = "region", times: Sequence[float] | float | None = None,
                   component: str | int | None = None,
                   ax_limits: Sequence[Sequence[float]] | None = None, *,
                   slice_at: tuple[str, float] | str | None = None, thickness: float | None = None,
                   projection: str | None = None) -> Figure:
    """Particle positions at chosen snapshot times, one panel each.

    `tree` is an opened result (``xarray.open_datatree``) or a path to one. `color` is
    ``"region"``, ``"group"`` (categorical colours named from ``flag_meanings``; group -1
    is "no group", grey) or a dumped per-particle variable (continuous colormap, one shared
    colour scale and colorbar over the drawn particles; a diverging map when the values
    change sign). A vector or tensor variable is shown by one `component` (a coordinate
    label such as ``"x"`` or ``"xy"`` -- in 3D ``stressd`` has xx yy zz xy yz xz -- or an
    index; default the first). `times` are simulated times (the nearest snapshot is
    drawn); default all snapshots, at most six spread evenly. `ax_limits` is
    ``((hmin, hmax), (vmin, vmax))`` in position units for the panel's horizontal and
    vertical axes (either may be None; a 1D result takes the horizontal only): only the
    particles inside are drawn and set the colour scale, so that a window can leave out
    a particle flung far away. Default the extent of the drawn particles, shared by all
    panels.

    1D runs are drawn as the variable against x, 2D runs in the x-y plane. An axisymmetric
    run (root attribute ``geometry``; x is the radius r, y the axis) is drawn mirrored,
    each particle also at (-r, y), so the panel shows the whole cross-section through the
    axis; in the mirror the components odd in x (``x``, ``xy``) change sign
    (``variables.mirror_sign``) and the horizontal axis reads ``r (cm), mirrored``. A 3D
    run is drawn as one of two views onto the plane of the two other axes, in x, y, z order
    (along x: y right, z up; along y: x, z; along z: x, y):

    * a slice (`slice_at`, the default): the particles within a slab of `thickness`
      about the axis-aligned plane ``(axis, offset)`` (or ``"axis=offset"``), chosen
      afresh at each time. Default plane z = 0, default thickness
      :data:`SLICE_SPACINGS` lattice spacings (the root attribute ``spacing``, else the
      median nearest-neighbour distance);
    * a projection along the axis `projection`: every particle.

    Both are seen from the side that gives a right-handed view (+x, -y, +z), the
    particles nearest the viewer drawn on top. Each panel's title names the view
    (``slice z = 0 ± 0.025 cm``, ``projection along z, seen from +z``). A slice or
    projection of a 1D or 2D result, both at once, or a thickness with a projection
    raise a ValueError, as does a slice that holds no particle at any drawn time.
    """
    if isinstance(tree, (str, Path)):
        with xr.open_datatree(tree) as opened:
            return plot_snapshots(opened, color, times, component, ax_limits, slice_at=slice_at,
                                  thickness=thickness, projection=projection)

    snaps = _group(tree, "snapshots")
    if "position" not in snaps or snaps.sizes.get("time", 0) == 0:
        raise ValueError("the result holds no snapshots")
    position = snaps["position"]
    ndim = position.sizes.get("axis", 1) if "axis" in position.dims else 1
    view, plane, along = _check_view(ndim, slice_at, thickness, projection)
    categorical = color in _CATEGORICAL
    if not categorical and color not in per_particle_variables(snaps):
        available = ", ".join(["region", "group", *[v for v in per_particle_variables(snaps)
                                                      if v not in _CATEGORICAL]])
        raise ValueError(f"no per-particle variable {color!r} in the snapshots; available: {available}")
    if categorical and color not in snaps:
        raise ValueError(f"the snapshots hold no {color!r} variable")
    if categorical and component is not None:
        raise ValueError(f"{color!r} is categorical; it takes no component (got {component!r})")

    time = snaps["time"]
    time_units = str(time.attrs.get("units", "") or "")
    snap_times = np.asarray(time.values, dtype=float)
    picked = _pick_times(snap_times, times)

    pos = np.asarray(position.isel(time=picked).values, dtype=float)  # (panel, particle, axis)
    if pos.ndim == 2:
        pos = pos[..., None]
    axis_names = ([str(a) for a in snaps["axis"].values] if "axis" in snaps.coords
                  else ["x", "y", "z"][:ndim])
    pos_units = _units_text(position)
    spacing = _spacing(tree, pos[0])

    # What each panel draws: horizontal and vertical axis, and the particles in drawing order.
    view_text = ""
    if view == "flat":
        h, v = 0, (1 if ndim >= 2 else None)
        drawn = [np.flatnonzero(np.all(np.isfinite(p), axis=1)) for p in pos]
    else:
        names = [a.lower() for a in axis_names]
        normal_name = plane[0] if view == "slice" else along
        if normal_name not in names:
            raise ValueError(f"the result has no axis {normal_name!r}; its axes: {', '.join(axis_names)}")
        normal = names.index(normal_name)
        h, v = [i for i in range(3) if i != normal]
        sign = -1.0 if normal == 1 else 1.0  # right-handed view: seen from +x, -y, +z
        seen = f"seen from {'-' if sign < 0 else '+'}{axis_names[normal]}"
        if view == "slice":
            offset = plane[1]
            half = 0.5 * (float(thickness) if thickness is not None else SLICE_SPACINGS * spacing)
            view_text = (f"slice {axis_names[normal]} = {_length(offset, '')} ± "
                         f"{_length(half, pos_units)}")
        else:
            view_text = f"projection along {axis_names[normal]}, {seen}"
        drawn = []
        for p in pos:
            keep = np.all(np.isfinite(p), axis=1)
            if view == "slice":
                keep &= np.abs(p[:, normal] - offset) <= half
            index = np.flatnonzero(keep)
            drawn.append(index[np.argsort(sign * p[index, normal], kind="stable")])  # far first
        if not any(len(d) for d in drawn):
            finite = pos[..., normal][np.isfinite(pos[..., normal])]
            span = (f"; the particles span {axis_names[normal]} = {_length(finite.min(), '')} "
                    f"to {_length(finite.max(), pos_units)}") if finite.size else ""
            raise ValueError(f"no particle lies within the {view_text} at the drawn times{span}")
    mirrored = _axisymmetric(tree)
    if mirrored:  # each particle twice: particle i + n is the mirror image of particle i
        nparticle = pos.shape[1]
        flip = np.array([mirror_sign(a.lower()) for a in axis_names])  # (-1, 1): x -> -x
        pos = np.concatenate([pos, pos * flip], axis=1)
        drawn = [np.concatenate([d, d + nparticle]) for d in drawn]
    limits = list(ax_limits) if ax_limits is not None else []
    limits += [None] * (2 - len(limits))
    if v is None and limits[1] is not None:
        raise ValueError("a 1D result is drawn against x alone: it takes no vertical window")
    window = [(a, lim) for a, lim in ((h, limits[0]), (v, limits[1]))
              if a is not None and lim is not None]
    if window:  # only what the window shows, so that it sets the colour scale too
        drawn = [d[np.all([(lo <= p[d, a]) & (p[d, a] <= hi) for a, (lo, hi) in window], axis=0)]
                 for p, d in zip(pos, drawn)]
        if not any(len(d) for d in drawn):
            raise ValueError("no particle lies within the window at the drawn times")
    every = np.unique(np.concatenate(drawn)) if drawn else np.zeros(0, dtype=int)

    # Colour data.
    if categorical:
        cat_var = snaps[color]
        codes = np.asarray(cat_var.values)
        if mirrored:
            codes = np.concatenate([codes, codes])
        shown_codes = {int(c) for c in np.unique(codes[every])} if codes.ndim == 1 else None
        cats = [c for c in _categories(cat_var) if shown_codes is None or c[0] in shown_codes]
        lookup = {v_: c for v_, _, c in cats}
        cat_colours = np.array([lookup.get(int(v_), NO_GROUP_COLOUR) for v_ in codes], dtype=object)
        values = None
    else:
        field, comp_label = _component_values(snaps, color, component)
        values = np.asarray(field.isel(time=picked).values, dtype=float)  # (panel, particle)
        if mirrored:
            values = np.concatenate([values, mirror_sign(comp_label) * values], axis=1)
        shown_values = np.concatenate([values[k][d] for k, d in enumerate(drawn)])
        finite = shown_values[np.isfinite(shown_values)]
        vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        if vmin < 0 < vmax:
            cmap = colormaps["coolwarm"]  # grey at zero: visible on white
            bound = max(-vmin, vmax)
            vmin, vmax = -bound, bound
        else:
            cmap = colormaps["viridis"]
        if vmin == vmax:
            vmin, vmax = vmin - 0.5 * (abs(vmin) or 1.0), vmax + 0.5 * (abs(vmax) or 1.0)
        norm = Normalize(vmin, vmax)
        shown = snaps[color]
        if comp_label is not None:
            long_name = str(shown.attrs.get("long_name", "") or color)
            shown = shown.copy()
            shown.attrs["long_name"] = f"{long_name}, {comp_label}"
        cbar_label = axis_label(shown, color, 48)

    # Extent and layout.
    two = v is not None
    cols_hv = [h, v] if two else [h]
    shown_pos = np.concatenate([pos[k][d][:, cols_hv] for k, d in enumerate(drawn)])
    lo, hi = shown_pos.min(axis=0), shown_pos.max(axis=0)
    pad = 1.5 * spacing
    x0, x1 = limits[0] or (lo[0] - pad, hi[0] + pad)
    y0, y1 = (limits[1] or (lo[1] - pad, hi[1] + pad)) if two else (0.0, 1.0)
    n = len(picked)
    aspect = (x1 - x0) / (y1 - y0) if two and y1 > y0 else 1.6
    rows, cols = _grid(n, aspect) if two else (n, 1)
    panel_h = min(5.5, 11.0 / rows) if two else 1.8
    panel_w = min(max((panel_h - 0.7) * aspect + 0.35, 1.6), 15.0 / cols) if two else 9.0
    if two:
        panel_h = min(panel_h, (panel_w - 0.35) / aspect + 0.7)
    if view_text:
        panel_h += 0.25  # the second title line
    extra_w = 1.6 if (categorical or values is not None) else 0.3
    fig = new_figure(figsize=(cols * panel_w + extra_w + 0.8, rows * panel_h + 1.0), dpi=150)
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=two)
    for ax in axes.flat[n:]:
        ax.set_visible(False)

    def label(i: int) -> str:
        name = "r" if mirrored and i == 0 else axis_names[i]
        text = f"{name} ({pos_units})" if pos_units else name
        return f"{text}, mirrored" if mirrored and i == 0 else text

    diameter = DISC_SCALE * spacing
    mappable = None
    for k, (ax, index) in enumerate(zip(axes.flat, picked)):
        p, order = pos[k], drawn[k]
        if two:
            offsets = p[order][:, [h, v]]
            coll = EllipseCollection(np.full(len(order), diameter), np.full(len(order), diameter),
                                     np.zeros(len(order)), units="xy", offsets=offsets,
                                     offset_transform=ax.transData, linewidths=0)
            if categorical:
                coll.set_facecolor(list(cat_colours[order]))
            else:
                coll.set_array(values[k][order])
                coll.set_cmap(cmap)
                coll.set_norm(norm)
                mappable = coll
            ax.add_collection(coll, autolim=False)
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            ax.set_aspect("equal", adjustable="box")
        else:  # 1D: the variable (or 0) against x
            x = p[order][:, 0]
            if categorical:
                ax.scatter(x, np.zeros_like(x), s=8, c=list(cat_colours[order]), linewidths=0)
                ax.set_yticks([])
            else:
                mappable = ax.scatter(x, values[k][order], s=6, c=values[k][order], cmap=cmap,
                                      norm=norm, linewidths=0)
                ax.set_ylabel(textwrap.fill(cbar_label, 30), fontsize="small")
            ax.set_xlim(x0, x1)
            ax.grid(True, alpha=0.3)
        title = _time_label(float(snap_times[index]), time_units)
        ax.set_title(f"{title}\n{view_text}" if view_text else title, fontsize="medium")
        ax.tick_params(labelsize="small")
        if two:
            if k % cols == 0:
                ax.set_ylabel(label(v))
            if k // cols == rows - 1 or k + cols >= n:
                ax.set_xlabel(label(h))
                ax.xaxis.set_tick_params(labelbottom=True)
        elif k == n - 1:
            ax.set_xlabel(label(h))

    visible = [ax for ax in axes.flat[:n]]
    if categorical:
        handles = [Line2D([], [], linestyle="none", marker="o", markersize=9, markerfacecolor=c,
                          markeredgewidth=0, label=name) for _, name, c in cats]
        fig.legend(handles=handles, loc="outside right center", title=color, frameon=False)
    elif mappable is not None:
        cbar = fig.colorbar(mappable, ax=visible, shrink=0.85 if rows == 1 else 0.6, aspect=30)
        cbar.set_label(cbar_label)
    title = _suptitle(tree)
    if title:
        fig.suptitle(title)
    return fig


# --------------------------------------------------------------------------- history


def _common_word(names: list[str]) -> str:
    last = {n.split()[-1] for n in names if n.split()}
    return last.pop() if len(last) == 1 else "value"


def plot_history(tree: Any, variables: Sequence[str] | str = DEFAULT_HISTORY) -> Figure:
    """History variables against time (in us when time is in s).

    Scalar variables that share units are drawn together in one panel (the default energy
    balance: kinetic, internal and total energy); any other variable gets its own panel.
    A variable with a `region` dim has one curve per region, one with an `axis` dim one per
    axis component (both: colour per region, line style per axis). Unknown names raise a
    ValueError listing the available ones. `tree` is an opened result or a path to one.
    """
    if isinstance(tree, (str, Path)):
        with xr.open_datatree(tree) as opened:
            return plot_history(opened, variables)
    if isinstance(variables, str):
        variables = [variables]
    variables = list(dict.fromkeys(variables))
    hist = _group(tree, "history")
    available = [name for name, v in hist.data_vars.items() if "time" in v.dims]
    unknown = [v for v in variables if v not in available]
    if unknown:
        raise ValueError(f"no history variable {', '.join(map(repr, unknown))}; "
                         f"available: {', '.join(available) or '(none)'}")
    if not variables:
        raise ValueError(f"no history variables asked for; available: {', '.join(available)}")

    # Panels: scalars grouped by units, others alone.
    panels: list[list[str]] = []
    by_units: dict[str, list[str]] = {}
    for name in variables:
        var = hist[name]
        if var.dims == ("time",):
            units = str(var.attrs.get("units", ""))
            if units in by_units:
                by_units[units].append(name)
                continue
            by_units[units] = [name]
            panels.append(by_units[units])
        else:
            panels.append([name])

    time = hist["time"]
    factor, tlabel = time_scale(str(time.attrs.get("units", "") or ""))
    t = np.asarray(time.values, dtype=float) * factor
    fig = new_figure(figsize=(9.0, 1.0 + 2.6 * len(panels)), dpi=150)
    axes = fig.subplots(len(panels), 1, squeeze=False, sharex=True)[:, 0]
    styles = ["-", "--", ":", "-."]
    scalar_colours = iter(_PALETTE)

    for ax, names in zip(axes, panels):
        if len(names) > 1:
            long_names = [str(hist[n].attrs.get("long_name", "") or n) for n in names]
            units = _units_text(hist[names[0]])
            ylabel = _common_word(long_names) + (f" ({units})" if units else "")
        else:
            ylabel = axis_label(hist[names[0]], names[0], 34)
        for name in names:
            var = hist[name].transpose("time", ...)
            extra = [d for d in var.dims if d != "time"]
            long_name = str(var.attrs.get("long_name", "") or name)
            if not extra:
                ax.plot(t, np.asarray(var.values, dtype=float),
                        label=long_name if len(names) > 1 else None,
                        color=next(scalar_colours, None), linewidth=1.4)
                continue
            stacked = var.stack(_curve=extra) if len(extra) > 1 else var.rename({extra[0]: "_curve"})
            labels = []
            for j in range(stacked.sizes["_curve"]):
                parts, colour, style = [], None, "-"
                for d in extra:
                    i = int(np.unravel_index(j, [var.sizes[e] for e in extra])[extra.index(d)])
                    label = (str(hist[d].values[i]) if d in hist.coords else f"{d} {i}")
                    parts.append(label)
                    if d == "region":
                        colour = _PALETTE[i % len(_PALETTE)]
                    elif len(extra) > 1:
                        style = styles[i % len(styles)]
                labels.append(" ".join(parts))
                ax.plot(t, np.asarray(stacked.isel(_curve=j).values, dtype=float), label=labels[-1],
                        color=colour, linestyle=style, linewidth=1.4)
        ax.set_ylabel(ylabel, fontsize="small")
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize="small")
        if len(ax.lines) > 1:
            ax.legend(fontsize="small", frameon=False, ncols=1 if len(ax.lines) <= 4 else 2)
    axes[-1].set_xlabel(f"time ({tlabel})" if tlabel else "time")
    axes[0].set_xlim(t.min() if t.size else 0.0, t.max() if t.size else 1.0)
    title = _suptitle(tree)
    if title:
        fig.suptitle(title)
    return fig


# --------------------------------------------------------------------------- files


def plot_result(path: str | Path, out_dir: str | Path | None = None, color: str = "region",
                times: Sequence[float] | None = None, history: Sequence[str] | None = None,
                fmt: str = "png", *, slice_at: tuple[str, float] | str | None = None,
                thickness: float | None = None, projection: str | None = None,
                ax_limits: Sequence[Sequence[float] | None] | None = None) -> list[Path]:
    """Write the figures of result file `path`; return their paths.

    ``<stem>_snapshots_<color><view>.<fmt>`` (see :func:`plot_snapshots`, which takes
    `ax_limits`, and `slice_at`, `thickness` and `projection` for a 3D result; `<view>` is
    empty for the default view and names an asked one: ``_slice_x0.1``,
    ``_projection_z``, see :func:`view_suffix`; skipped when the file holds no
    snapshots) and ``<stem>_history.<fmt>`` (the `history` variables, default kinetic,
    internal and total energy; skipped when the file holds no history) go into `out_dir`
    (created if needed; default the file's folder). Both figures are drawn before either is written,
    so a ValueError (an unknown variable, a slice of a 2D result) leaves nothing behind.
    Existing figures of those names are overwritten. Matches ``sphstudy plot RESULT.nc
    [--color VAR] [--time T ...] [--history VAR ...] [--slice AXIS=OFFSET [--thickness D]
    | --projection AXIS] [--xlim A B] [--ylim A B] [-o DIR]``; an empty `times` or
    `history` means the default.
    """
    path = Path(path)
    out = Path(out_dir) if out_dir is not None else path.parent
    fmt = fmt.lstrip(".")
    figures: list[tuple[Path, Figure]] = []
    with xr.open_datatree(path) as tree:
        snaps = _group(tree, "snapshots")
        if "position" in snaps and snaps.sizes.get("time", 0) > 0:
            fig = plot_snapshots(tree, color=color, times=list(times) if times else None,
                                 ax_limits=ax_limits, slice_at=slice_at, thickness=thickness,
                                 projection=projection)
            name = f"{path.stem}_snapshots_{color}{view_suffix(slice_at, projection)}.{fmt}"
            figures.append((out / name, fig))
        elif slice_at is not None or projection is not None or thickness is not None:
            raise ValueError("the result holds no snapshots to slice or project")
        hist = _group(tree, "history")
        names = list(history) if history else [v for v in DEFAULT_HISTORY if v in hist]
        if hist.sizes.get("time", 0) > 0 and names:
            figures.append((out / f"{path.stem}_history.{fmt}", plot_history(tree, names)))
    out.mkdir(parents=True, exist_ok=True)
    for target, fig in figures:
        save_figure(fig, target)
    return [target for target, _ in figures]
