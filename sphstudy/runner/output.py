"""The result file: one netCDF4 file per run, written as the run goes.

Groups ``/history``, ``/probes/<name>`` and ``/snapshots`` each have an unlimited ``time``
dimension that their recorder appends to (:class:`Series`). The root carries CF-style
global attributes and the validated spec as JSON from the start, so the file alone says
how it was made; the run summary (``status``, ``reason``, ...) is added at the end, so a
file without ``status`` is a run that has not finished. The file is synced after every
snapshot and every :data:`BATCH` history and probe records (a restart dump carries the
records still buffered: ``Series.state``); a run killed between two syncs leaves a
file that reads whole up to the last. (HDF5 has no atomic commit: a kill inside a
sync, a fraction of a millisecond, may leave that sync's last record unwritten.) A
write that fails (a full disk, a file size limit) is a
:class:`~sphstudy.io.atomic.WriteError` naming the file.
"""

import functools
import sys
from datetime import datetime, timezone

import netCDF4
import numpy as np

from solver import PAIR_COUNTS, derived

from .. import __version__
from ..io.atomic import WriteError
from ..spec import SpecError
from ..units import unit
from ..variables import HISTORY, INTERFACE, PARTICLE

CONVENTIONS = "CF-1.10"
AXES = ("x", "y", "z")
#: History and probe records written at once, and their chunk length along ``time``.
BATCH = 256


def _history_dims(name, ndim):
    if name.startswith("group_"):
        return ("time", "group", "axis")
    if name in INTERFACE:
        return ("time", "group_pair", "count")[: ndim + 1]
    if name.startswith("region_"):
        return ("time", "region", "axis")[: ndim + 1]
    return ("time", "axis")[: ndim + 1]


def _snapshot_dims(name, ndim):
    vector = name in ("position", "velocity")
    return ("time", "particle", "axis" if vector else "component")[: ndim + 1]


def _probe_dims(name, ndim):
    return ("time", "component")[: ndim + 1]


def _writes(method):
    """Turn the errors netCDF4 raises for a failed write (``RuntimeError: NetCDF: HDF
    error``, or an ``OSError``) into a :class:`WriteError` naming the file."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except WriteError:
            raise
        except (OSError, RuntimeError) as exc:
            path = self.path if isinstance(self, ResultFile) else self.results.path
            raise WriteError(path, exc) from exc

    return wrapper


class Series:
    """The variables of one group along its ``time`` dimension, appended a record at a time.

    The first record creates the variables (its shapes and dtypes; dimensions from
    ``dims(name, ndim)``, attributes from ``attrs(name)``): defining a variable syncs the
    file, so none is defined once records are being written, and a file killed between
    two syncs reads as it was at the first. Records then wait in a buffer of ``batch`` and
    are written when it is full or on :meth:`write`; the owner syncs (:class:`ResultFile`).
    Chunks are one batch long and each variable caches one chunk, so memory does not grow
    with the number of records.
    """

    def __init__(self, results, group, dims, attrs, batch, coordinates=()):
        self.results, self.group = results, group
        self.dims, self.attrs = dims, attrs
        self.batch = batch
        self.coordinates = coordinates  # non-dimension coordinates along time
        self.count = 0  # records appended, written or not
        self.pending = []

    @_writes
    def append(self, record):
        if "time" not in self.group.variables:
            for name, value in record.items():
                self._create(name, np.asarray(value))
            self.results.dirty = True
        self.pending.append(record)
        self.count += 1
        if len(self.pending) >= self.batch:
            self.write()

    def _create(self, name, value):
        dims = self.dims(name, value.ndim)
        var = self.group.createVariable(name, value.dtype, dims,
                                        chunksizes=(self.batch, *value.shape),
                                        fill_value=np.nan if value.dtype.kind == "f" else None)
        var.set_var_chunk_cache(size=max(value.nbytes * self.batch, 1))
        attrs = dict(self.attrs(name))
        if self.coordinates and name not in ("time", *self.coordinates):
            attrs["coordinates"] = " ".join(self.coordinates)
        var.setncatts(attrs)

    @_writes
    def write(self):
        """Write the buffered records."""
        if not self.pending:
            return
        start = self.count - len(self.pending)
        for name in self.pending[0]:
            self.group[name][start:self.count] = np.array([r[name] for r in self.pending])
        self.pending = []
        self.results.dirty = True

    def written(self):
        """Records in the file (a resumed run may find more than it has appended)."""
        return len(self.group.dimensions["time"])

    def state(self):
        """Where the series is, for a restart dump: the records in the file (``count``)
        and, as stacked arrays (``pending.<name>``), those still buffered. A dump then
        needs no write or sync of the result file, which costs more than the dump."""
        out = {"count": self.count - len(self.pending)}
        if self.pending:
            out.update({f"pending.{name}": np.array([r[name] for r in self.pending])
                        for name in self.pending[0]})
        return out

    def resume(self, saved):
        """Continue after the file's first ``count`` records (a restart dump's
        :meth:`state`; later ones are written again) with the dump's buffered records."""
        count = int(saved["count"])
        if self.written() < count:
            raise SpecError([("", f"result file {self.results.path} holds {self.written()} "
                                  f"records in {self.group.path}, fewer than its restart "
                                  f"dump's {count}; start again without --resume")])
        self.count = count
        pending = {k[len("pending."):]: v for k, v in saved.items() if k.startswith("pending.")}
        self._check_pending(pending)
        for k in range(len(next(iter(pending.values()), ()))):
            self.append({name: values[k] for name, values in pending.items()})

    def _check_pending(self, pending):
        """Refuse buffered records from a dump that the file's variables cannot take (a
        crafted or foreign dump): numbers only, as many of each, at most a batch, and the
        names and shapes of the group's variables along ``time`` once it has them."""
        variables = {name: var for name, var in self.group.variables.items()
                     if var.dimensions[:1] == ("time",)}
        lengths = {v.shape[0] if v.ndim else 0 for v in pending.values()}
        fits = (len(lengths) <= 1 and all(0 < k <= self.batch for k in lengths)
                and all(v.dtype.kind in "biuf" for v in pending.values()))
        if fits and pending and variables:
            fits = set(pending) == set(variables) and all(
                variables[name].shape[1:] == v.shape[1:] for name, v in pending.items())
        if not fits:
            raise SpecError([("", f"the restart dump's buffered records do not fit "
                                  f"{self.group.path} of {self.results.path}; start again "
                                  "without --resume")])


class ResultFile:
    """The result file of a run, open for appending while the run goes."""

    def __init__(self, ds, path, system):
        self.ds, self.path, self.system = ds, path, system
        self.series = []
        self.dirty = False  # written since the last sync
        self._time = {"units": unit(system, "time"), "long_name": "simulated time"}

    @classmethod
    def create(cls, path, spec, scene):
        """A new file at ``path`` holding the root attributes known before the run."""
        try:
            ds = netCDF4.Dataset(path, "w", format="NETCDF4")
        except OSError as exc:
            raise WriteError(path, exc) from exc
        results = cls(ds, path, spec.units)
        results.start(spec, scene)
        return results

    @_writes
    def start(self, spec, scene):
        """The root attributes known before the run."""
        self.ds.setncatts({
            "Conventions": CONVENTIONS,
            "title": spec.title,
            "source": f"sphstudy {__version__}",
            "units_system": spec.units,
            "spec": spec.to_json(),
            "nparticles": len(scene.state.m),
            "spacing": scene.spacing,
            "geometry": spec.geometry,
        })
        self.ds.sync()

    @classmethod
    def reopen(cls, path, spec):
        """The file of an interrupted run of ``spec``, to continue; a missing, unreadable
        or foreign file is a :class:`SpecError` (its samples before the dump are lost)."""
        try:
            ds = netCDF4.Dataset(path, "a")
        except OSError:
            raise SpecError([("", f"result file {path} is missing or unreadable, so its "
                                  "restart dump cannot be continued; start again without "
                                  "--resume")])
        if getattr(ds, "spec", None) != spec.to_json():
            ds.close()
            raise SpecError([("", f"result file {path} was made by a different spec than "
                                  "its restart dump; start again without --resume")])
        return cls(ds, path, spec.units)

    def _group(self, path, coords, sizes=(), static=(), attrs=None):
        """The group at ``path``; a new one gets its fixed dimensions, coordinates,
        time-independent variables (name -> dims, values, attrs) and attributes."""
        try:
            return self.ds[path]  # a reopened file's
        except (KeyError, IndexError):  # netCDF4's for a missing parent, a missing group
            group = self.ds.createGroup(path)
        group.createDimension("time", None)
        for name, size in {**{k: len(v) for k, v in coords.items()}, **dict(sizes)}.items():
            group.createDimension(name, size)
        for name, values in coords.items():
            group.createVariable(name, str, (name,))[:] = np.array(values, dtype=object)
        for name, (dims, values, var_attrs) in dict(static).items():
            group.createVariable(name, values.dtype, dims)[:] = values
            group[name].setncatts(var_attrs)
        if attrs:
            group.setncatts(attrs)
        return group

    def _series(self, group, dims, table, batch, coordinates=()):
        def attrs(name):  # a name not in the table (the snapshots' step) has none
            if name == "time":
                return self._time
            return table[name].attrs(self.system) if name in table else {}

        series = Series(self, group, dims, attrs, batch, coordinates)
        self.series.append(series)
        return series

    def history(self, scene, pairs=None):
        """Totals and per-region sums; per group pair too when ``pairs`` names them."""
        coords = {"region": scene.region_names, "axis": AXES[: scene.numerics.dim]}
        if pairs is not None:
            coords.update(group=scene.group_names, group_pair=pairs, count=PAIR_COUNTS)
        return self._series(self._group("/history", coords), _history_dims,
                            {**HISTORY, **INTERFACE}, BATCH)

    def probe(self, name, attrs, variables, dim):
        """One probe's variables over time; ``attrs`` say what the probe is."""
        coords = {"component": derived.stress_components(dim)} if "stressd" in variables else {}
        return self._series(self._group(f"/probes/{name}", coords, attrs=attrs), _probe_dims,
                            PARTICLE, BATCH)

    def snapshots(self, scene, variables):
        """Per-particle fields, written as taken, with each particle's region and group."""
        coords = {"axis": AXES[: scene.numerics.dim]}
        if "stressd" in variables:
            coords["component"] = derived.stress_components(scene.numerics.dim)
        region = scene.state.mat.astype(np.int32)
        static = {
            "region": (("particle",), region, {
                **PARTICLE["region"].attrs(self.system),
                "flag_values": np.arange(len(scene.region_names)),
                "flag_meanings": " ".join(scene.region_names)}),
            "group": (("particle",), scene.group.astype(np.int32), {
                **PARTICLE["group"].attrs(self.system),
                "flag_meanings": " ".join(scene.group_names)}),
        }
        group = self._group("/snapshots", coords, sizes={"particle": len(region)}, static=static)
        return self._series(group, _snapshot_dims, PARTICLE, 1, coordinates=("step",))

    @_writes
    def sync(self):
        """Make what was written so far the file's content (readable after a kill)."""
        if self.dirty:
            self.ds.sync()
            self.dirty = False

    def flush(self):
        """Write every buffered record and sync."""
        for series in self.series:
            series.write()
        self.sync()

    def close(self):
        """Write what is buffered and close: the file ends at the last sample, unfinished.
        The file is closed even when that last write fails."""
        if not self.ds.isopen():
            return
        try:
            self.flush()
        finally:
            try:
                self.ds.close()
            except (OSError, RuntimeError):
                pass  # the failure that brought us here is the one to report

    @_writes
    def finish(self, summary, command=None):
        """Write the rest, check every group holds exactly its records, add the summary."""
        self.flush()
        for series in self.series:
            if series.written() != series.count:
                raise AssertionError(f"{self.path}: {series.group.path} holds {series.written()} "
                                   f"records, the run took {series.count}")
        stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
        self.ds.setncatts({"history": f"{stamp}: " + " ".join(command or sys.argv), **summary})
        self.ds.close()
