"""A result's snapshots as files for other tools: today VTK XML for ParaView.

``export(result, output, fmt="vtu")`` writes into the folder ``output`` (default: the
result's stem + ``_vtu``, beside it)

* ``<stem>_<k>.vtu``, one per snapshot time ``k`` (zero-padded to 4 digits or more), an
  unstructured grid of the particles as ``vertex`` cells, written by meshio (binary,
  zlib-compressed); points are the positions padded to 3 coordinates with zeros (1D and
  2D results; a 3D one has all three);
* ``<stem>.pvd``, the collection ParaView opens as a time series: one
  ``<DataSet timestep="t" part="0" file="<stem>_<k>.vtu"/>`` per snapshot, in time
  order, ``t`` the simulated time (shortest ``repr`` of the double, so it reads back
  exactly). Its leading XML comment says where the file came from and the units of the
  time, the points and every array (meshio's VTU writer writes no field data, so this
  is where units are), and what the region and group numbers mean.

Point data of every file: every per-particle variable of ``/snapshots`` but
``position`` (the points), under its own name and with its own dtype (booleans as
``uint8``): scalars as they are; vectors (an ``axis`` dimension) padded to 3 components
by axis label (``x``, ``y``, ``z``); symmetric tensors (a dimension whose labels are
pairs of axis letters, such as ``stressd``'s ``xx yy zz xy``) as 9 components, the 3x3
matrix row by row (``xx xy xz yx yy yz zx zy zz``, what ParaView's tensor filters take),
components the result does not hold (``xz``, ``yz`` in plane strain or uniaxial strain,
where they are zero) written as 0; any other extra dimension as that many components.
Time-independent per-particle variables (``region``, ``group``, ``int32``) are in every
file, and ``particle`` (``int64``) is each point's index along the result's
``particle`` dimension.

The folder appears whole or not at all: everything is written into a hidden temporary
folder beside it (``.<name>.<pid>.tmp``) that is renamed to ``output`` at the end and
removed on any failure or interrupt. An existing ``output`` is refused
(:class:`ExportRefused`) unless ``force``, and even then only when it holds nothing
but ``.vtu`` and ``.pvd`` files (an earlier export), so a mistyped ``-o`` never removes
anything else; it is replaced by renaming it aside, renaming the new folder in and
removing the old one. A file or tree that is not a run's result with snapshots is a
:class:`NotAResult`; a write that fails is a :class:`~sphstudy.io.atomic.WriteError`
naming the file under its final name.
"""

from __future__ import annotations

import os
import re
import shutil
import xml.etree.ElementTree as ET
from contextlib import suppress
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .atomic import WriteError

if TYPE_CHECKING:  # the CLI imports this module for ExportFormat alone
    import xarray as xr

__all__ = ["ExportFormat", "ExportRefused", "NotAResult", "check_output", "default_output",
           "export", "open_result", "per_particle_variables", "point_data", "points",
           "snapshots", "write_vtu"]

AXES = ("x", "y", "z")
#: The 9 components of a tensor in a VTU file: the 3x3 matrix row by row.
TENSOR_COMPONENTS = tuple(a + b for a in AXES for b in AXES)
#: What an earlier export's folder may hold for ``force`` to replace it.
EXPORT_SUFFIXES = (".vtu", ".pvd")
#: Point-data name of each point's particle index.
PARTICLE_INDEX = "particle"


class ExportFormat(str, Enum):
    """The formats ``sphstudy export`` writes."""

    vtu = "vtu"


class NotAResult(ValueError):
    """A file or tree that is not a run's result holding snapshots."""


class ExportRefused(ValueError):
    """An output folder that is not to be replaced."""


# --------------------------------------------------------------------------- reading


def open_result(path: str | Path) -> xr.DataTree:
    """Open result file ``path`` (lazily; the caller closes it). A file that netCDF cannot
    read or that holds no snapshots is a :class:`NotAResult`."""
    import xarray as xr

    try:
        tree = xr.open_datatree(path)
    except (OSError, ValueError) as exc:  # not netCDF (or HDF5), or not what xarray reads
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        if "IO backends" in first:  # xarray's words for a file no engine recognises
            first = "not a netCDF file"
        raise NotAResult(f"{path}: cannot be read as a result file ({first})") from exc
    try:
        snapshots(tree)
    except NotAResult as exc:
        tree.close()
        raise NotAResult(f"{path}: {exc}") from None
    return tree


def snapshots(tree: Any) -> xr.Dataset:
    """The ``/snapshots`` dataset of an opened result; a :class:`NotAResult` when it has
    none, or none with particle positions at one time at least."""
    try:
        snaps = tree["snapshots"].to_dataset()
    except (KeyError, AttributeError, TypeError):
        raise NotAResult("not a result file with snapshots (it has no /snapshots group)") \
            from None
    position = snaps.get("position")
    if position is None or position.dims[:2] != ("time", "particle") or position.ndim != 3:
        raise NotAResult("not a result file with snapshots (/snapshots has no "
                         "position(time, particle, axis))")
    if snaps.sizes["time"] == 0:
        raise NotAResult("the result holds no snapshots (none was taken)")
    return snaps


def _labels(snaps: xr.Dataset, dim: str) -> list[str]:
    if dim in snaps.coords:
        return [str(v) for v in snaps[dim].values]
    return [str(i) for i in range(snaps.sizes[dim])]


def _axis_slots(labels: list[str]) -> list[int] | None:
    """Where each axis label goes in 3 components; None unless every label is an axis."""
    return [AXES.index(a) for a in labels] if all(a in AXES for a in labels) else None


def _tensor_slots(labels: list[str]) -> list[tuple[int, int]] | None:
    """(row, column) of each label of a symmetric tensor's components (``xy``); None
    unless every label is a pair of axis letters."""
    if not all(len(a) == 2 and a[0] in AXES and a[1] in AXES for a in labels):
        return None
    return [(AXES.index(a[0]), AXES.index(a[1])) for a in labels]


def _pad_vector(values: np.ndarray, slots: list[int]) -> np.ndarray:
    out = np.zeros((values.shape[0], 3), dtype=values.dtype)
    out[:, slots] = values
    return out


def _tensor(values: np.ndarray, slots: list[tuple[int, int]]) -> np.ndarray:
    """(n, 9): the symmetric 3x3 matrix of each particle, row by row."""
    out = np.zeros((values.shape[0], 3, 3), dtype=values.dtype)
    for c, (i, j) in enumerate(slots):
        out[:, i, j] = values[:, c]
        out[:, j, i] = values[:, c]
    return out.reshape(-1, 9)


def per_particle_variables(snaps: xr.Dataset) -> list[str]:
    """The per-particle variables of a result's snapshots, but the positions."""
    return [name for name, v in snaps.data_vars.items()
            if "particle" in v.dims and name != "position"]


def _layout(snaps: xr.Dataset, name: str) -> tuple[str, Any]:
    """How variable ``name`` goes into a file: ("scalar" | "vector" | "tensor" | "other",
    slots)."""
    extra = [d for d in snaps[name].dims if d not in ("time", "particle")]
    if not extra:
        return "scalar", None
    if len(extra) == 1:
        labels = _labels(snaps, extra[0])
        if (slots := _axis_slots(labels)) is not None:
            return "vector", slots
        if (slots := _tensor_slots(labels)) is not None:
            return "tensor", slots
    return "other", None


def points(snaps: xr.Dataset, k: int) -> np.ndarray:
    """(n, 3) positions of the particles at snapshot ``k``, zeros in the missing axes."""
    values = np.asarray(snaps["position"].isel(time=k).transpose("particle", ...).values)
    return _pad_vector(values, _axis_slots(_labels(snaps, snaps["position"].dims[2])))


def point_data(snaps: xr.Dataset, k: int) -> dict[str, np.ndarray]:
    """Every per-particle array of snapshot ``k`` as it goes into a VTU file (see the
    module docstring), plus the particle index."""
    out: dict[str, np.ndarray] = {}
    for name in per_particle_variables(snaps):
        var = snaps[name]
        if "time" in var.dims:
            var = var.isel(time=k)
        values = np.asarray(var.transpose("particle", ...).values)
        if values.dtype.kind == "b":
            values = values.astype(np.uint8)
        if values.dtype.kind not in "iuf":
            continue  # VTK arrays are numbers
        kind, slots = _layout(snaps, name)
        if kind == "vector":
            values = _pad_vector(values, slots)
        elif kind == "tensor":
            values = _tensor(values, slots)
        elif kind == "other":
            values = values.reshape(values.shape[0], -1)
        out[name] = values
    out[PARTICLE_INDEX] = np.arange(snaps.sizes["particle"], dtype=np.int64)
    return out


# --------------------------------------------------------------------------- writing


def _comment_text(text: str) -> str:
    """``text`` made safe inside an XML comment (no ``--``, no trailing ``-``)."""
    return re.sub(r"-(?=-)", "- ", text).rstrip("-")


def _units_of(var: xr.DataArray) -> str:
    return str(var.attrs.get("units", "") or "") or "?"


def _description(tree: Any, snaps: xr.Dataset, source: str) -> str:
    """The pvd's leading comment: where it came from, units and meanings."""
    attrs = dict(getattr(tree, "attrs", {}) or {})
    lines = [f"sphstudy export of {source}"
             + (f": {attrs['title']}" if attrs.get("title") else ""),
             f"units ({attrs.get('units_system', 'as in the result')}), [1]: dimensionless",
             f"  timestep [{_units_of(snaps['time'])}]: simulated time",
             f"  points [{_units_of(snaps['position'])}]: particle position, x y z"]
    for name in per_particle_variables(snaps):
        var = snaps[name]
        kind, _ = _layout(snaps, name)
        text = str(var.attrs.get("long_name", "") or "")
        if kind == "vector":
            text += "; 3 components, x y z"
        elif kind == "tensor":
            text += "; 9 components, the 3x3 matrix row by row: " + " ".join(TENSOR_COMPONENTS)
        meanings = str(var.attrs.get("flag_meanings", "") or "").split()
        if meanings:
            values = var.attrs.get("flag_values")
            values = range(len(meanings)) if values is None else np.atleast_1d(values)
            text += "; " + ", ".join(f"{int(v)} {m}" for v, m in zip(values, meanings))
        lines.append(f"  {name} [{_units_of(var)}]: {text}")
    lines.append(f"  {PARTICLE_INDEX} [1]: index of the particle in the result")
    return "\n" + _comment_text("\n".join(lines)) + "\n"


def _pvd(entries: list[tuple[float, str]], description: str) -> bytes:
    root = ET.Element("VTKFile", type="Collection", version="0.1",
                      byte_order="LittleEndian" if np.little_endian else "BigEndian")
    root.append(ET.Comment(description))
    collection = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(float(t)), part="0", file=name)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_vtu(tree: Any, folder: Path, stem: str, source: str = "",
              final: Path | None = None) -> list[Path]:
    """Write the VTU series of ``tree``'s snapshots and its pvd into the existing folder
    ``folder``; the paths written. ``final`` (default ``folder``) is the folder named in
    a :class:`WriteError`."""
    import meshio  # only when writing: reading a result, or the CLI's options, need none

    folder = Path(folder)
    final = folder if final is None else Path(final)
    snaps = snapshots(tree)
    times = np.asarray(snaps["time"].values, dtype=float)
    width = max(4, len(str(len(times) - 1)))
    cells = [meshio.CellBlock("vertex", np.arange(snaps.sizes["particle"]).reshape(-1, 1))]
    written, entries = [], []
    for k, t in enumerate(times):
        name = f"{stem}_{k:0{width}d}.vtu"
        mesh = meshio.Mesh(points(snaps, k), cells, point_data=point_data(snaps, k))
        try:
            meshio.write(folder / name, mesh, file_format="vtu")
        except OSError as exc:
            raise WriteError(final / name, exc) from exc
        written.append(folder / name)
        entries.append((t, name))
    pvd = folder / f"{stem}.pvd"
    try:
        pvd.write_bytes(_pvd(entries, _description(tree, snaps, source or stem)))
    except OSError as exc:
        raise WriteError(final / pvd.name, exc) from exc
    written.append(pvd)
    return written


WRITERS = {ExportFormat.vtu: write_vtu}


def default_output(result: str | Path, fmt: ExportFormat | str = ExportFormat.vtu) -> Path:
    """The folder ``export`` writes to by default: ``<stem>_<fmt>`` beside the result."""
    result = Path(result)
    return result.with_name(f"{result.stem}_{ExportFormat(fmt).value}")


def check_output(output: str | Path, force: bool = False) -> None:
    """Refuse (:class:`ExportRefused`) an existing ``output`` unless ``force`` and it is
    an earlier export's folder (nothing in it but ``.vtu`` and ``.pvd`` files)."""
    output = Path(output)
    if not (output.exists() or output.is_symlink()):
        return
    if not force:
        raise ExportRefused(f"{output} exists; pass --force to replace it")
    if output.is_symlink() or not output.is_dir():
        raise ExportRefused(f"{output} exists and is not a folder; it is not replaced, "
                            "even with --force")
    others = [p.name for p in output.iterdir()
              if not (p.is_file() and not p.is_symlink() and p.suffix in EXPORT_SUFFIXES)]
    if others:
        shown = ", ".join(sorted(others)[:3]) + (", ..." if len(others) > 3 else "")
        raise ExportRefused(f"{output} holds files that are not an export's ({shown}); "
                            "it is not replaced, even with --force")


def _move_in(tmp: Path, output: Path) -> None:
    """Rename ``tmp`` to ``output``, an existing ``output`` first renamed aside (and
    removed once the new one is in place, or renamed back if that fails)."""
    old = None
    if output.exists():
        old = output.with_name(f".{output.name}.{os.getpid()}.old")
        os.rename(output, old)
    try:
        os.rename(tmp, output)
    except OSError:
        if old is not None:
            os.rename(old, output)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def export(result: str | Path | Any, output: str | Path | None = None,
           fmt: ExportFormat | str = ExportFormat.vtu, force: bool = False,
           name: str | None = None) -> list[Path]:
    """Export the snapshots of ``result`` (a result file, or an opened result tree with
    ``output`` given) into the folder ``output`` (see the module docstring); the paths
    of the files, under their final names. ``name`` is the result file's name, whose
    stem the files take (default: the file's; for a tree, ``output``'s name less
    ``_vtu``)."""
    fmt = ExportFormat(fmt)
    if isinstance(result, (str, Path)):
        result = Path(result)
        target = Path(output) if output is not None else default_output(result, fmt)
        with open_result(result) as tree:
            return _export(tree, target, fmt, force, name or result.name)
    if output is None:
        raise TypeError("export of an opened tree needs an output folder")
    output = Path(output)
    return _export(result, output, fmt, force, name)


def _export(tree: Any, output: Path, fmt: ExportFormat, force: bool,
            name: str | None) -> list[Path]:
    snapshots(tree)  # a NotAResult before anything is written
    stem = Path(name).stem if name else output.name.removesuffix(f"_{fmt.value}")
    source = name or "a result tree"
    check_output(output, force)
    where = Path(os.path.abspath(output))  # "." and ".." have a name to rename too
    tmp = where.with_name(f".{where.name}.{os.getpid()}.tmp")
    try:
        shutil.rmtree(tmp, ignore_errors=True)  # a killed export's, of this pid
        try:
            tmp.mkdir()
        except OSError as exc:
            raise WriteError(output, exc) from exc
        written = WRITERS[fmt](tree, tmp, stem, source=source, final=output)
        try:
            _move_in(tmp, where)
        except OSError as exc:
            raise WriteError(output, exc) from exc
    finally:
        with suppress(OSError):
            shutil.rmtree(tmp)
    return [output / p.name for p in written]
