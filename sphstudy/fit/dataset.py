"""``DIR/fit.nc``: every evaluation, and per fit its optimum, uncertainty, bracket, best
series and measures, one dimension per reference axis (docs/choices.md, "Fits").

Dimensions: ``evaluation`` (every model point, by parameter values), ``parameter`` (the
fitted fields), the reference axes (as a study names them; none without axes),
``sample`` (the reference's samples, NaN-padded) and ``side`` (a bracket's lower and
upper end).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..io.atomic import write_with
from ..study.collect import coord_values, provenance
from ..units import unit
from .objective import UNCERTAINTY_NOTE
from .search import PENALTY
from .selection import quantity

if TYPE_CHECKING:
    from .session import FitOutcome

__all__ = ["fit_dataset", "fit_path", "open_fit", "write_fit_dataset"]


def fit_path(directory: str | Path) -> Path:
    """Where a fit directory's dataset is."""
    return Path(directory) / "fit.nc"


def _selection_text(sel: Any) -> str:
    parts = [f"{name} {getattr(sel, name)}" for name in ("probe", "group_pair", "group", "region",
                                                          "component")
             if getattr(sel, name) is not None]
    return sel.variable + (f" ({', '.join(parts)})" if parts else "")


def fit_dataset(outcome: FitOutcome, command: list[str] | None = None) -> xr.Dataset:
    """The dataset of a finished fit (layout in the module docstring)."""
    fit = outcome.fit
    obj = fit.objective
    dims = tuple(d.name for d in fit.dims)
    shape = tuple(d.size for d in fit.dims)
    system = fit.base_spec.units
    vunits, tunits = unit(system, quantity(obj)), unit(system, "time")
    evs = outcome.evaluations
    npoints, nsamples = len(fit.points), max(len(s.t) for s in outcome.references)

    def per_fit(values: Any, rest: tuple[str, ...], attrs: dict[str, Any], dtype: Any = float):
        array = np.asarray(values, dtype=dtype)
        return xr.Variable((*dims, *rest), array.reshape(shape + array.shape[1:]), attrs)

    def padded(rows: list[np.ndarray], fill: Any = np.nan) -> np.ndarray:
        out = np.full((npoints, nsamples), fill)
        for j, row in enumerate(rows):
            out[j, :len(row)] = row
        return out

    coords: dict[str, Any] = {
        "parameter": xr.Variable(("parameter",), np.array([p.field for p in fit.parameters], str),
                                 {"long_name": "fitted run-spec field"}),
        "side": xr.Variable(("side",), np.array(["lower", "upper"], str)),
    }
    for d in fit.dims:
        for f in d.fields:
            coords[d.coords[f]] = xr.Variable((d.name,), coord_values(d.values[f]),
                                              {"long_name": f"reference axis: run-spec field {f}",
                                               "field": f})
    scaled = {"units": "1"} if obj.scale == "relative" else {"units": vunits}
    results = outcome.results
    best = [outcome.optimum_index(j) for j in range(npoints)]
    optimum = [r.optimum or (np.nan,) * len(fit.parameters) for r in results]
    window = fit.window
    in_window = [np.ones(len(s.t), bool) if window is None
                 else (s.t >= window[0]) & (s.t <= window[1]) for s in outcome.references]
    data = {
        "value": xr.Variable(("evaluation", "parameter"),
                             np.array([ev.values for ev in evs], float).reshape(len(evs), -1),
                             {"long_name": "parameter values of the evaluation"}),
        "case_key": xr.Variable(("evaluation",), np.array([ev.key or "" for ev in evs], str),
                                {"long_name": "case key: the run is cases/<case_key>.nc "
                                              "(empty: the spec was invalid there)"}),
        "status": xr.Variable(("evaluation",), np.array([ev.status for ev in evs], str),
                              {"long_name": "how the run ended: completed, unstable, failed, "
                                            "or invalid (the spec at these values)"}),
        "reason": xr.Variable(("evaluation",), np.array([ev.reason for ev in evs], str),
                              {"long_name": "why the run did not complete (empty when it did)"}),
        "grid": xr.Variable(("evaluation",), np.array([ev.grid for ev in evs], bool),
                            {"long_name": "the evaluation is a point of the first batch's grid"}),
        "objective": per_fit(outcome.objective, ("evaluation",), {
            **scaled, "long_name": f"objective: {obj.norm} norm of the {obj.scale} residuals",
            "comment": "per fit and evaluation; NaN where the run gives no usable series"}),
        "mean_square_residual": per_fit(outcome.mean_square, ("evaluation",), {
            "long_name": f"mean squared {obj.scale} residual (relative: units 1; absolute: "
                         f"the square of {vunits})"}),
        "optimum": per_fit(optimum, ("parameter",), {"long_name": "best parameter values"}),
        "objective_at_optimum": per_fit(
            [np.nan if k is None else outcome.objective[j, k] for j, k in enumerate(best)], (),
            {**scaled, "long_name": "objective at the optimum"}),
        "uncertainty": per_fit(outcome.uncertainty, ("parameter",), {
            "long_name": "standard uncertainty of the optimum (a lower bound)",
            "method": UNCERTAINTY_NOTE}),
        "bracket": per_fit([r.bracket or [(np.nan, np.nan)] * len(fit.parameters)
                            for r in results], ("parameter", "side"), {
            "long_name": "final bracket: one parameter, the nearest evaluations on either "
                         "side of the optimum; two, the extent of the final simplex"}),
        "optimum_case_key": per_fit(["" if k is None else evs[k].key for k in best], (),
                                    {"long_name": "case key of the optimum's run"}, str),
        "reference_case_key": per_fit([p.key or "" for p in fit.points], (),
                                      {"long_name": "case key of the reference run (empty: "
                                                    "a file reference)"}, str),
        "converged": per_fit([r.converged for r in results], (),
                             {"long_name": "the optimiser met its tolerance"}, bool),
        "message": per_fit([r.message for r in results], (),
                           {"long_name": "the optimiser's message"}, str),
        "evaluations_requested": per_fit([r.requested for r in results], (),
                                         {"long_name": "points this fit evaluated, grid "
                                                       "included"}, np.int64),
        "samples": per_fit(outcome.samples, (), {"long_name": "reference samples compared "
                                                              "(inside the window)"}, np.int64),
        "sample_time": per_fit(padded([s.t for s in outcome.references]), ("sample",),
                               {"units": tunits, "long_name": "time of the reference sample"}),
        "reference": per_fit(padded([s.y for s in outcome.references]), ("sample",),
                             {"units": vunits, "long_name": f"reference: {_selection_text(obj)}"}),
        "best_fit": per_fit(padded(outcome.best), ("sample",), {
            "units": vunits, "long_name": f"best fit: {_selection_text(obj)}, interpolated "
                                          "onto the reference's times"}),
        "in_window": per_fit(padded(in_window, False), ("sample",),
                             {"long_name": "the sample is compared (inside the window)"}, bool),
    }
    for m in fit.measures:
        attrs = {"units": unit(system, quantity(m)), "long_name": f"{m.statistic} of "
                 f"{_selection_text(m)}"}
        best_values, reference_values = outcome.measures[m.label]
        data[f"best_{m.label}"] = per_fit(best_values, (), {
            **attrs, "long_name": attrs["long_name"] + ", best fit"})
        data[f"reference_{m.label}"] = per_fit(reference_values, (), {
            **attrs, "long_name": attrs["long_name"] + ", reference run (NaN: a file)"})
    attrs = {
        **provenance(fit.spec.title, command or ["sphstudy", "fit"]),
        "fit": fit.spec.model_dump_json(),
        "units_system": system,
        "objective": f"{obj.norm} norm of the {obj.scale} residuals of "
                     f"{_selection_text(obj)}, the model interpolated linearly onto the "
                     "reference's times inside the window",
        "window": "the whole reference" if window is None else f"[{window[0]:g}, {window[1]:g}] "
                                                                  f"{tunits}",
        "optimiser": ("grid batch, then minimize_scalar(method='bounded') between the best "
                      "grid point's neighbours" if len(fit.parameters) == 1 else
                      "grid batch, then Nelder-Mead within the bounds from the best grid "
                      "point") + f"; failed runs count as {PENALTY:g} times the worst usable "
                                 "grid objective",
        "uncertainty": UNCERTAINTY_NOTE,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_fit_dataset(outcome: FitOutcome, command: list[str] | None = None) -> Path:
    """Write ``DIR/fit.nc`` (netCDF4) atomically; return its path."""
    path = fit_path(outcome.directory)
    dataset = fit_dataset(outcome, command)
    write_with(path, lambda tmp: dataset.to_netcdf(tmp, engine="netcdf4"))
    return path


def open_fit(directory: str | Path) -> xr.Dataset:
    """The dataset of a fit directory, loaded into memory."""
    with xr.open_dataset(fit_path(directory), engine="netcdf4") as ds:
        return ds.load()
