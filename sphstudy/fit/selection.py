"""One recorded series of a run: whether a run spec records it, and reading it from a
result file.

A history or interface variable lives in ``/history``, a probe variable in
``/probes/<name>``; besides time a variable may have a group pair, group or region
(chosen by name) and an axis, pair count or stress component (chosen by index). The
dimensions each variable has are those ``sphstudy.runner.output`` gives it, spelt here
too so that checking a fit never loads the solver.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from ..spec import RunSpec
from ..variables import HISTORY, INTERFACE, PARTICLE
from .spec import Selection

__all__ = ["Series", "check_selection", "group_pairs", "quantity", "read_series", "resolve"]

_NAMED = ("group_pair", "group", "region")
_VECTOR_QUANTITIES = ("length", "momentum")


@dataclass(frozen=True)
class Series:
    """Samples of one variable: strictly increasing times `t` and values `y`."""

    t: np.ndarray
    y: np.ndarray

    @classmethod
    def of(cls, t: np.ndarray, y: np.ndarray) -> Series:
        """From samples in time order, keeping the last of samples at equal times."""
        t, y = np.asarray(t, float), np.asarray(y, float)
        keep = np.ones(len(t), bool)
        keep[:-1] = np.diff(t) > 0
        return cls(t[keep], y[keep])


def quantity(sel: Selection) -> str:
    """The units quantity (``sphstudy.units``) of the selected variable."""
    table = PARTICLE if sel.probe else {**HISTORY, **INTERFACE}
    return table[sel.variable].quantity


def _dims(sel: Selection) -> tuple[str, ...]:
    """The variable's dimensions besides time."""
    name = sel.variable
    if sel.probe:
        return ("component",) if name == "stressd" else ()
    if name.startswith("group_"):
        return ("group", "axis")
    if name in INTERFACE:
        return ("group_pair", "count") if name == "interface_pairs" else ("group_pair",)
    vector = HISTORY[name].quantity in _VECTOR_QUANTITIES
    if name.startswith("region_"):
        return ("region", "axis") if vector else ("region",)
    return ("axis",) if vector else ()


def group_pairs(spec: RunSpec) -> list[str]:
    """The interface pairs a run records, ``a-b`` in group order."""
    names = list(spec.groups)
    return [f"{a}-{b}" for i, a in enumerate(names) for b in names[i + 1:]]


def resolve(sel: Selection, spec: RunSpec) -> Selection:
    """`sel`, which `spec` records (:func:`check_selection`), with the default group
    pair (the first of `spec`) filled in."""
    if "group_pair" in _dims(sel) and sel.group_pair is None:
        return sel.model_copy(update={"group_pair": group_pairs(spec)[0]})
    return sel


def _listing(names: list[str]) -> str:
    return ", ".join(names) or "none"


def check_selection(sel: Selection, spec: RunSpec, loc: str, what: str) -> list[tuple[str, str]]:
    """(field path, reason) for each reason `spec` (`what`: "model", "reference") does
    not record the series `sel`, the paths under `loc`."""
    name = sel.variable
    if sel.probe is None and name not in HISTORY and name not in INTERFACE:
        if name in PARTICLE:
            return [(f"{loc}.probe", f"{name!r} is a per-particle variable: name the probe "
                                     "that records it")]
        return [(f"{loc}.variable", f"unknown variable {name!r} (history: {_listing(list(HISTORY))}; "
                                    f"interface: {_listing(list(INTERFACE))}; or a probe's)")]
    problems = []
    if sel.probe is not None:
        probes = {p.name: p for p in spec.output.probes}
        if name in HISTORY or name in INTERFACE:
            return [(f"{loc}.probe", f"{name!r} is a history variable, not a probe's")]
        if sel.probe not in probes:
            return [(f"{loc}.probe", f"no probe {sel.probe!r} in the {what} spec (its probes: "
                                     f"{_listing(list(probes))})")]
        recorded = probes[sel.probe].variables
        if name not in recorded:
            problems.append((f"{loc}.variable", f"probe {sel.probe!r} of the {what} spec does not "
                                                f"record {name!r} (it records: {_listing(recorded)})"))
    elif name in INTERFACE and len(spec.groups) < 2:
        problems.append((f"{loc}.variable", f"{name!r} is recorded only with two or more groups; "
                                            f"the {what} spec has {len(spec.groups)}"))
    dims = _dims(sel)
    choices = {"group_pair": group_pairs(spec), "group": list(spec.groups),
               "region": list(spec.regions)}
    for dim in _NAMED:
        given = getattr(sel, dim)
        if dim not in dims:
            if given is not None:
                problems.append((f"{loc}.{dim}", f"{name!r} has no {dim} dimension"))
        elif given is None and dim != "group_pair":
            problems.append((f"{loc}.{dim}", f"{name!r} is per {dim}: name one "
                                             f"({_listing(choices[dim])})"))
        elif given is not None and given not in choices[dim]:
            problems.append((f"{loc}.{dim}", f"no {dim} {given!r} in the {what} spec "
                                             f"({_listing(choices[dim])})"))
    indexed = [d for d in dims if d not in _NAMED]
    if sel.component is not None:
        if not indexed:
            problems.append((f"{loc}.component", f"{name!r} has no component dimension"))
        elif indexed[0] == "axis" and sel.component >= spec.dimension:
            problems.append((f"{loc}.component", f"component {sel.component} is beyond the "
                                                 f"{spec.dimension} axes of the {what} spec"))
    return problems


def read_series(path: str | Path, sel: Selection) -> tuple[Series, str]:
    """The series `sel` of the result file `path` and its units; a ValueError when the
    file does not hold it."""
    group = f"probes/{sel.probe}" if sel.probe else "history"
    with xr.open_dataset(path, group=group, engine="netcdf4") as ds:
        if sel.variable not in ds:
            raise ValueError(f"{path} has no {sel.variable!r} in /{group}")
        var = ds[sel.variable]
        index = {}
        for dim in var.dims[1:]:
            if dim in _NAMED:
                names = [str(v) for v in ds[dim].values]
                if getattr(sel, dim) not in names:
                    raise ValueError(f"{path}: no {dim} {getattr(sel, dim)!r} (it has "
                                     f"{_listing(names)})")
                index[dim] = names.index(getattr(sel, dim))
            else:
                k = sel.component or 0
                if k >= var.sizes[dim]:
                    raise ValueError(f"{path}: component {k} is beyond the {var.sizes[dim]} "
                                     f"entries of {dim}")
                index[dim] = k
        y = np.asarray(var.isel(index).values, float)
        return Series.of(ds["time"].values, y), str(var.attrs.get("units", ""))
