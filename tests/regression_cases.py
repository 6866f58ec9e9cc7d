"""Fingerprints of every run in ``studies/``, for the results-unchanged test.

Every run spec in ``studies/`` and every case of every study spec there runs for
:data:`STEPS` steps (:data:`GROUPED_STEPS` with groups in 1D and 2D), each distinct run
once; its fingerprint is the final history record, the numeric summary (classification
measures, verification errors) and a sha256 of each snapshot and probe
variable. ``python tests/regression_cases.py`` writes them to :data:`RECORD`; the test
compares a fresh computation with the recorded file, exactly.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numba
import numpy as np
import yaml

from sphstudy.runner import run
from sphstudy.spec import load_spec, parse_spec
from sphstudy.spec.loading import file_kind
from sphstudy.study import load_study
from sphstudy.study.expand import case_key

REPO = Path(__file__).resolve().parents[1]
STUDIES = REPO / "studies"
RECORD = Path(__file__).parent / "data" / "regression" / "fingerprints.json"
STEPS = 30
#: Steps of a 1D or 2D scene with groups: far enough (about 15 us of the seed scene)
#: that the plate has struck the cone and the interface has gone into tension, where the
#: coupling acts (in seed_partial.yaml 1090 tension pairs at step 800, 1250 at 1200,
#: none before step 500). A 3D scene runs STEPS (its 60000 particles would take an hour
#: to get there on 2 cores; the 3D coupling is held by tests/test_disconnect.py).
GROUPED_STEPS = 800
#: The thread count of the fingerprints: the pair pass adds each particle's terms per
#: thread and then over the threads in order (solver/forces.py), so a result is exact
#: for a given thread count, and differs at round-off between thread counts.
THREADS = 2
#: Summary attributes that depend on the machine, not on the physics.
NOT_PHYSICS = {"wall_time", "particle_steps_per_second", "history", "command"}


def runs():
    """(name, run-spec mapping) of every run spec and every study case in studies/."""
    for path in sorted(STUDIES.rglob("*.yaml")):
        rel = path.relative_to(STUDIES).as_posix()
        kind = file_kind(yaml.safe_load(path.read_text()))
        if kind == "study":
            study = load_study(path)
            for case in study.cases:
                yield f"{rel}: {case.label()}", case.data
        elif kind == "run":
            yield rel, json.loads(load_spec(path).to_json())


def fingerprints_by_name(runs):
    """Name -> fingerprint of each of `runs`, each distinct run computed once: cases with
    the same canonical spec (``case_key``: welded at any factor, a study case equal to a
    run spec) are one run, as in a study."""
    seen: dict[str, dict] = {}
    result = {}
    for name, data in runs:
        key = case_key(parse_spec(data))
        if key not in seen:
            seen[key] = json.loads(json.dumps(fingerprint(data)))
        result[name] = seen[key]
    return result


def _digest(values):
    return hashlib.sha256(np.ascontiguousarray(values).tobytes()).hexdigest()


def fingerprint(data):
    """The fingerprint of one run-spec mapping run for STEPS steps."""
    data = json.loads(json.dumps(data))
    grouped = data.get("groups") and data["dimension"] < 3
    data.setdefault("control", {})["max_steps"] = GROUPED_STEPS if grouped else STEPS
    threads = numba.get_num_threads()
    numba.set_num_threads(THREADS)
    try:
        tree = run(parse_spec(data))
    finally:
        numba.set_num_threads(threads)
    hist = tree["history"].to_dataset()
    out = {"history": {name: np.asarray(var.isel(time=-1).values).tolist()
                       for name, var in hist.data_vars.items()
                       if name not in NOT_PHYSICS and var.dtype.kind in "biuf"}}
    out["history_samples"] = int(hist.sizes["time"])
    out["summary"] = {k: (v.item() if hasattr(v, "item") else v)
                      for k, v in tree.attrs.items()
                      if k not in NOT_PHYSICS and k != "spec" and not isinstance(v, np.ndarray)
                      and k not in ("Conventions", "title", "source", "geometry")}
    snaps = tree["snapshots"].to_dataset()
    out["snapshots"] = {name: _digest(var.values) for name, var in snaps.data_vars.items()}
    if "probes" in tree:
        out["probes"] = {f"{p}/{name}": _digest(var.values)
                         for p, node in tree["probes"].children.items()
                         for name, var in node.to_dataset().data_vars.items()}
    return out


def record():
    result = fingerprints_by_name(runs())
    RECORD.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    sys.exit(record())
