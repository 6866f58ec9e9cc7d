"""The result file: one netCDF4 file per run, written through ``xarray.DataTree``.

Groups: ``/history``, ``/probes/<name>``, ``/snapshots``. The root carries CF-style
global attributes and the validated spec as JSON, so the file alone says how it was made.
Files are written under a temporary name and renamed, so a crash never leaves half a file.
"""

import sys
from datetime import datetime, timezone

import xarray as xr

from .. import __version__
from ..io.atomic import write_with

CONVENTIONS = "CF-1.10"


def build_tree(spec, scene, recorders, summary):
    """Assemble the result tree; ``summary`` holds status, reason, steps, wall time, ..."""
    system = spec.units
    attrs = {
        "Conventions": CONVENTIONS,
        "title": spec.title,
        "source": f"sphstudy {__version__}",
        "history": f"{datetime.now(timezone.utc).isoformat(timespec='seconds')}: "
                   + " ".join(summary.pop("command", None) or sys.argv),
        "units_system": system,
        "spec": spec.to_json(),
        "nparticles": len(scene.state.m),
        "spacing": scene.spacing,
        **summary,
    }
    nodes = {
        "/": xr.Dataset(attrs=attrs),
        "/history": recorders.history.dataset(scene, system),
        "/snapshots": recorders.snapshots.dataset(scene, system),
    }
    for probe in recorders.probes:
        nodes[f"/probes/{probe.name}"] = probe.dataset(scene, system)
    return xr.DataTree.from_dict(nodes)


def write_atomic(tree, path):
    """Write ``tree`` (a DataTree or Dataset) to ``path`` as netCDF4, whole or not at all."""
    write_with(path, lambda tmp: tree.to_netcdf(tmp, engine="netcdf4"))
