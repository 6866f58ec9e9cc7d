"""One ``xarray.Dataset`` per study, gathered from its case files (``DIR/study.nc``).

One dimension per study dimension, history and probe series resampled onto one time grid
(NaN after a case's end), per-case status, measures and final interface values; cases of
one run share its values. The layout is documented in docs/choices.md ("Studies").
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .. import __version__
from ..io.atomic import write_with
from ..variables import CASE as CASE_MEASURES
from .expand import Study
from .store import CaseStore

__all__ = ["FINAL_VARIABLES", "RESAMPLE_POINTS", "RESAMPLING", "SCALARS", "collect_study", "open_study",
           "study_path", "write_study_dataset"]

RESAMPLE_POINTS = 201
FINAL_VARIABLES = ("interface_gap", "com_separation", "interface_coupled_fraction")
RESAMPLING = (
    f"history and probe series resampled by linear interpolation onto {RESAMPLE_POINTS} "
    "times from 0 to the largest control.max_time of the cases; values after a case's own "
    "end time (its last sample) are NaN"
)
CONVENTIONS = "CF-1.10"
#: Per-case scalar variables; a history series of the same name gets a ``history_`` prefix.
SCALARS = ("status", "reason", "case_key", "wall_time", "steps", "particle_steps_per_second",
           "end_time")
_KEPT_ATTRS = ("units", "long_name")


def provenance(title: str, command: list[str]) -> dict[str, str]:
    """The CF global attributes every collected dataset opens with (study and fit)."""
    return {"Conventions": CONVENTIONS, "title": title, "source": f"sphstudy {__version__}",
            "history": f"{datetime.now(timezone.utc).isoformat(timespec='seconds')}: "
                       + " ".join(command)}


def study_path(directory: str | Path) -> Path:
    """Where a study directory's collected dataset is."""
    return Path(directory) / "study.nc"


def _attrs(var: xr.DataArray | xr.Variable) -> dict[str, Any]:
    return {k: var.attrs[k] for k in _KEPT_ATTRS if k in var.attrs}


def coord_values(values: list[Any]) -> np.ndarray:
    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=str)
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=float if any(isinstance(v, float) for v in values) else np.int64)
    return np.array([json.dumps(v) for v in values], dtype=str)


def _unique_times(t: np.ndarray) -> np.ndarray:
    """Indexes keeping the last sample of each time, so the times strictly increase."""
    keep = np.ones(len(t), bool)
    keep[:-1] = np.diff(t) > 0
    return np.nonzero(keep)[0]


def _resample(values: np.ndarray, t: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Linear interpolation along axis 0 from times `t` onto `grid`; NaN past t[-1]."""
    values = np.asarray(values, dtype=float)
    flat = values.reshape(len(t), -1)
    out = np.full((len(grid), flat.shape[1]), np.nan)
    if len(t) == 0:
        return out.reshape((len(grid), *values.shape[1:]))
    keep = _unique_times(t)
    t, flat = t[keep], flat[keep]
    inside = (grid >= t[0]) & (grid <= t[-1] * (1 + 1e-12) + 1e-300)
    for j in range(flat.shape[1]):
        out[inside, j] = np.interp(grid[inside], t, flat[:, j])
    return out.reshape((len(grid), *values.shape[1:]))


def _series(ds: xr.Dataset, grid: np.ndarray, prefix: str = "") -> dict[str, Any]:
    """name -> (dims after time, resampled array, attrs, {dim: coord}) of time-dependent vars."""
    out = {}
    t = np.asarray(ds["time"].values, dtype=float)
    for name, var in ds.data_vars.items():
        if not var.dims or var.dims[0] != "time" or var.dtype.kind not in "biuf":
            continue
        rest = var.dims[1:]
        coords = {d: ds[d].values for d in rest if d in ds.coords}
        key = prefix + name
        if key in SCALARS:  # the history's wall_time series beside the case's wall_time
            key = f"history_{key}"
        out[key] = (rest, _resample(var.values, t, grid), _attrs(var), coords)
    return out


def _load_case(path: Path, grid: np.ndarray) -> dict[str, Any]:
    """Resampled series, final interface values and the time attrs of one case file."""
    with xr.open_datatree(path) as tree:
        hist = tree["history"].to_dataset().load()
        series = _series(hist, grid)
        if "probes" in tree:
            for name, node in tree["probes"].children.items():
                series.update(_series(node.to_dataset().load(), grid, f"probe_{name}_"))
        finals = {}
        for name in FINAL_VARIABLES:
            if name in hist and hist.sizes.get("time", 0):
                var = hist[name].isel(time=-1)
                coords = {d: hist[d].values for d in var.dims if d in hist.coords}
                finals[f"final_{name}"] = (var.dims, np.asarray(var.values, float),
                                           {**_attrs(hist[name]),
                                            "long_name": f"{hist[name].attrs.get('long_name', name)}"
                                                         ", at the end of the case"}, coords)
        time_attrs = _attrs(hist["time"])
        end_time = float(tree.attrs.get("end_time", np.nan))
    return {"series": series, "finals": finals, "time_attrs": time_attrs, "end_time": end_time}


def collect_study(study: Study, directory: str | Path, command: list[str] | None = None) -> xr.Dataset:
    """The dataset of a study from the case files in `directory` (missing cases are NaN)."""
    directory = Path(directory)
    shape = study.shape
    dims = tuple(d.name for d in study.dims)
    max_time = max(case.spec.control.max_time for case in study.cases)
    grid = np.linspace(0.0, max_time, RESAMPLE_POINTS)
    keys = list(study.unique())
    store = CaseStore(directory)
    outcomes = {key: store.outcome(key) for key in keys}
    loaded = {}
    for key in keys:
        if outcomes[key]["status"] in ("completed", "unstable"):
            loaded[key] = _load_case(store.result_path(key), grid)

    coords: dict[str, Any] = {}
    for d in study.dims:
        for f in d.fields:
            coords[d.coords[f]] = xr.Variable((d.name,), coord_values(d.values[f]),
                                              {"long_name": f"swept run-spec field {f}",
                                               "field": f})
    time_attrs = next((c["time_attrs"] for c in loaded.values()), {})
    coords["time"] = xr.Variable(("time",), grid, {**time_attrs, "long_name": "simulated time"})

    data: dict[str, xr.Variable] = {}

    def put_per_case(kind: str, base_dims: tuple[str, ...]) -> None:
        names: dict[str, tuple] = {}
        for c in loaded.values():
            for name, entry in c[kind].items():
                names.setdefault(name, entry)
        for name, (rest, array, attrs, rest_coords) in names.items():
            for dname, values in rest_coords.items():
                coords.setdefault(dname, xr.Variable((dname,), values))
            out = np.full((*shape, *array.shape), np.nan)
            for case in study.cases:
                entry = loaded.get(case.key, {}).get(kind, {}).get(name)
                if entry is not None and entry[1].shape == array.shape:
                    out[case.index] = entry[1]
            data[name] = xr.Variable((*dims, *base_dims, *rest), out, attrs)

    put_per_case("series", ("time",))
    put_per_case("finals", ())

    def scalar(name, values, attrs, dtype=float):
        data[name] = xr.Variable(dims, np.asarray(values, dtype=dtype).reshape(shape), attrs)

    ordered = sorted(study.cases, key=lambda c: c.index)
    info = [outcomes[c.key] for c in ordered]
    scalar("status", [i["status"] for i in info],
           {"long_name": "how the case ended: completed, unstable, failed or missing"}, str)
    scalar("reason", [str(i.get("reason") or "") for i in info],
           {"long_name": "why the case did not complete (empty when it did)"}, str)
    scalar("case_key", [c.key for c in ordered],
           {"long_name": "case key: result file cases/<case_key>.nc"}, str)

    def number(i, k):
        v = i.get(k)
        return np.nan if v is None else float(v)

    scalar("wall_time", [number(i, "wall_time") for i in info],
           {"units": "s", "long_name": "wall-clock time of the case's run"})
    scalar("steps", [number(i, "steps") for i in info], {"long_name": "number of time steps"})
    scalar("particle_steps_per_second", [number(i, "particle_steps_per_second") for i in info],
           {"units": "1/s", "long_name": "particles times steps per wall-clock second"})
    scalar("end_time", [number(i, "end_time") for i in info],
           {**time_attrs, "long_name": "simulated time at the end of the case"})
    for name, measure in CASE_MEASURES.items():
        present = [i[name] for i in info if name in i]
        if not present:
            continue
        long_name = measure.long_name
        attrs = {"long_name": long_name}
        if name == "detected_time":
            attrs.update(time_attrs, long_name=long_name)
        if isinstance(present[0], str):  # a case without a result: its status (failed, ...)
            scalar(name, [str(i.get(name, "" if name != "classification" else i["status"]))
                          for i in info], attrs, str)
        else:
            scalar(name, [number(i, name) for i in info], attrs)

    attrs = {
        **provenance(study.spec.title, command or ["sphstudy", "study"]),
        "study": study.spec.model_dump_json(),
        "resampling": RESAMPLING,
        "cases": len(study.cases),
        "unique_cases": len(keys),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_study_dataset(study: Study, directory: str | Path,
                        command: list[str] | None = None) -> Path:
    """Collect the study and write ``DIR/study.nc`` (netCDF4) atomically; return its path."""
    path = study_path(directory)
    dataset = collect_study(study, directory, command)
    write_with(path, lambda tmp: dataset.to_netcdf(tmp, engine="netcdf4"))
    return path


def open_study(directory: str | Path) -> xr.Dataset:
    """The collected dataset of a study directory, loaded into memory."""
    with xr.open_dataset(study_path(directory), engine="netcdf4") as ds:
        return ds.load()
