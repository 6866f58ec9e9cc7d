"""Measured time series read from a CSV or netCDF file, with their units.

A CSV file has a header row naming its columns, commas between cells and any number of
``#`` comment lines; a netCDF file is any file ``xarray`` opens (times are not decoded,
so ``units`` of a time variable stay what the file says). Every problem names the
spec field it comes from (``reference.value.name``: the missing column, and the ones
there are).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import xarray as xr

from .spec import Column

__all__ = ["read_record"]

_NETCDF_SUFFIXES = (".nc", ".nc4", ".netcdf", ".cdf")


def _missing(kind: str, name: str, names: list[str], path: Path) -> str:
    return f"no {kind} {name!r} in {path} (it has: {', '.join(names) or 'none'})"


def _read_csv(path: Path, columns: dict[str, Column]) -> tuple[dict, list]:
    text = path.read_text(encoding="utf-8")
    rows = [(n, row) for n, row in enumerate(csv.reader(io.StringIO(text)), 1)
            if row and not row[0].lstrip().startswith("#")]
    if not rows:
        return {}, [("reference.file", f"{path} has no header row")]
    header = [cell.strip() for cell in rows[0][1]]
    out, problems = {}, []
    for role, column in columns.items():
        if column.name not in header:
            problems.append((f"reference.{role}.name", _missing("column", column.name, header, path)))
            continue
        if column.units is None:
            problems.append((f"reference.{role}.units", "give the units (a CSV file has none)"))
        k = header.index(column.name)
        values = []
        for line, row in rows[1:]:
            cell = row[k].strip() if k < len(row) else ""
            try:
                values.append(float(cell))
            except ValueError:
                problems.append(("reference.file", f"{path} line {line}: {cell!r} in column "
                                                   f"{column.name!r} is not a number"))
                break
        out[role] = (np.array(values), column.units)
    return out, problems


def _read_netcdf(path: Path, columns: dict[str, Column]) -> tuple[dict, list]:
    with xr.open_dataset(path, decode_times=False) as ds:
        names = list(ds.variables)
        out, problems = {}, []
        for role, column in columns.items():
            if column.name not in ds.variables:
                problems.append((f"reference.{role}.name",
                                 _missing("variable", column.name, names, path)))
                continue
            var = ds[column.name]
            if var.ndim != 1:
                problems.append((f"reference.{role}.name", f"{column.name!r} in {path} has "
                                                           f"dimensions {var.dims}, not one"))
                continue
            units = column.units or var.attrs.get("units")
            if units is None:
                problems.append((f"reference.{role}.units", f"give the units ({column.name!r} "
                                                            f"in {path} has no units attribute)"))
            out[role] = (np.asarray(var.values, float), units)
    return out, problems


def read_record(path: Path, time: Column, value: Column) -> tuple[dict, list]:
    """``{"time": (values, units), "value": (values, units)}`` from the file `path`, and
    the problems found (field path, reason); a role with a problem may be missing."""
    columns = {"time": time, "value": value}
    try:
        if path.suffix.lower() in _NETCDF_SUFFIXES:
            out, problems = _read_netcdf(path, columns)
        else:
            out, problems = _read_csv(path, columns)
    except FileNotFoundError:
        return {}, [("reference.file", f"{path}: file not found")]
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        return {}, [("reference.file", f"{path}: cannot read it ({exc})")]
    if not problems and len(out["time"][0]) != len(out["value"][0]):
        problems.append(("reference.value.name", f"{value.name!r} has {len(out['value'][0])} "
                                                 f"values, {time.name!r} {len(out['time'][0])}"))
    return out, problems
