"""Restart dumps: what a run needs to continue exactly where it was, and nothing more.

A dump is an ``.npz`` archive written atomically beside the result as ``OUT.nc.restart``
and read with ``allow_pickle=False``, so loading one can never run code. It holds the
solver state and clocks, the stability monitor's numbers and the recorders' positions
in the result file (cadences, records written, interface data); the samples themselves
are in the result file, which a resumed run reopens. Its size is fixed by the scene, not
by the length of the run.
"""

import io
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from solver import State

from ..io.atomic import write_bytes
from ..spec import SpecError

VERSION = 3


def restart_path(output):
    """Where the restart dumps of a run writing ``output`` go."""
    output = Path(output)
    return output.with_name(output.name + ".restart")


@dataclass
class Saved:
    """A loaded dump: the state to resume and the numbers of everything around it."""

    state: State
    min_dt: float
    wall: float
    monitor: dict
    recorders: dict


def section(data, prefix):
    """The entries of a flat mapping under ``prefix.``, the prefix removed (dumps are flat:
    ``state.x``, ``recorders.history.count``, ...)."""
    return {k[len(prefix) + 1:]: v for k, v in data.items() if k.startswith(prefix + ".")}


class Restart:
    """The dumps of one run: when they are due, writing them and reading one back."""

    def __init__(self, output, interval, spec_json):
        self.path = restart_path(output) if output is not None else None
        self.interval = interval
        self.spec_json = spec_json
        self.next = interval if interval else np.inf

    def due(self, t):
        return self.path is not None and t >= self.next

    def advance(self, t):
        if self.interval:
            self.next = (np.floor(t / self.interval + 1e-9) + 1.0) * self.interval

    def write(self, sim, monitor, recorders, wall):
        """Dump, after syncing the result file: the records a dump counts are in the file,
        and those still buffered are in the dump (``Series.state``)."""
        recorders.sync()
        arrays = {"version": VERSION, "spec": np.array(self.spec_json),
                  "min_dt": sim.num.min_dt, "wall": wall, "next": self.next}
        for prefix, part in (("state", sim.state.to_dict()), ("monitor", monitor.state()),
                             ("recorders", recorders.state())):
            arrays.update({f"{prefix}.{k}": v for k, v in part.items()})
        archive = io.BytesIO()  # zipfile seeks back over each entry: in memory, then one write
        np.savez(archive, **arrays)
        write_bytes(self.path, archive.getbuffer())

    def _unknown(self):
        return SpecError([("", f"restart file {self.path} has an unknown format")])

    def check_scene(self, saved, fresh):
        """Refuse a dump whose state does not fit the scene ``fresh`` of its spec: every
        array's shape and dtype, and the arrays a run never changes (masses, regions,
        groups: the indexes the solver reads tables with) exactly. So a dump, however
        crafted, hands the compiled solver only arrays it can index safely."""
        for f in fields(fresh):
            new, old = getattr(fresh, f.name), getattr(saved, f.name)
            if isinstance(new, np.ndarray) and (np.shape(old) != new.shape
                                                or np.asarray(old).dtype != new.dtype):
                raise self._unknown()
        for name in ("m", "mat", "group"):
            if not np.array_equal(getattr(saved, name), getattr(fresh, name)):
                raise SpecError([("", f"restart file {self.path} does not hold the particles "
                                      "of its spec; remove it or run without --resume")])

    def load(self):
        """The dump as :class:`Saved`; one of another format (a pickle, object arrays) or
        made by a different spec is a :class:`SpecError`."""
        try:
            npz = np.load(self.path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:  # pickled, empty or unreadable
            raise self._unknown() from exc
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise self._unknown()
        try:
            with npz:
                data = {k: npz[k] for k in npz.files}
            if int(data["version"]) != VERSION:
                raise self._unknown()
            if str(data["spec"]) != self.spec_json:
                raise SpecError([("", f"restart file {self.path} was made by a different "
                                      "spec; remove it or run without --resume")])
            saved = Saved(state=State.from_dict(section(data, "state")),
                          min_dt=float(data["min_dt"]), wall=float(data["wall"]),
                          monitor=section(data, "monitor"), recorders=section(data, "recorders"))
            self.next = float(data["next"])
        except (KeyError, ValueError, TypeError, zipfile.BadZipFile) as exc:
            raise self._unknown() from exc
        return saved
