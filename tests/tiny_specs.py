"""Small synthetic run specs for tests: scenes of a few hundred particles that run in a
fraction of a second once numba has compiled the solver.

Every generator returns a fresh plain ``dict`` (what a YAML file would hold), so a test
can change it freely and write it with :func:`write_spec`, or validate it with
``parse_spec``. Keyword overrides are deep-merged into the result: mappings merge key by
key, anything else replaces (``tiny_spec(control={"max_steps": 10})`` keeps
``max_time``). :func:`put` and :func:`drop` change one field at a dotted path.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "AL_EOS",
    "AL_STRENGTH",
    "CU_EOS",
    "drop",
    "merge",
    "put",
    "tiny_1d_spec",
    "tiny_spec",
    "write_spec",
]

#: Aluminium 6061 (cgs), as in the seed deck.
AL_EOS = {"model": "linear_us_up", "c0": 5.24e5, "s": 1.55, "gamma0": 2.10,
          "solid_density": 2.7, "pmin": -6.0e9}
AL_STRENGTH = {"model": "elastic_perfectly_plastic", "shear_modulus": 2.65e11, "yield": 2.75e9}
#: Copper (SI).
CU_EOS = {"model": "linear_us_up", "c0": 3940.0, "s": 1.49, "gamma0": 2.0,
          "solid_density": 8930.0}


def merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Deep-merge `overrides` into `base` (in place, and returned): mappings merge, the rest replaces."""
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merge(base[key], value)
        else:
            base[key] = copy.deepcopy(value)
    return base


def _split(path: str) -> list[str | int]:
    return [int(p) if p.lstrip("-").isdigit() else p for p in path.split(".")]


def put(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """Set `value` at a dotted path (`regions.flyer.density`, list indexes as integers)."""
    *parents, last = _split(path)
    node: Any = data
    for part in parents:
        node = node.setdefault(part, {}) if isinstance(node, dict) else node[part]
    node[last] = value
    return data


def drop(data: dict[str, Any], path: str) -> dict[str, Any]:
    """Remove the entry at a dotted path."""
    *parents, last = _split(path)
    node: Any = data
    for part in parents:
        node = node[part]
    del node[last]
    return data


def tiny_spec(**overrides: Any) -> dict[str, Any]:
    """2D plane-strain aluminium block (10 x 10 particles) hitting another at 200 m/s, with strength.

    200 particles at spacing 0.05 cm, about 300 steps to ``max_time`` = 5 us. Output:
    history every step, a Lagrangian probe at the interface (pressure, sqrt_J2),
    snapshots every 1.25 us with pressure and density, restart dumps every 0.8 us.
    """
    spec = {
        "title": "tiny 2D block impact",
        "units": "cgs",
        "dimension": 2,
        "materials": {"eos": {"al": dict(AL_EOS)}, "strength": {"al": dict(AL_STRENGTH)}},
        "regions": {
            "flyer": {"shape": {"type": "box", "lower": [-0.5, 0.0], "upper": [0.0, 0.5]},
                      "density": 2.7, "velocity": [2.0e4, 0.0], "eos": "al", "strength": "al"},
            "target": {"shape": {"type": "box", "lower": [0.0, 0.0], "upper": [0.5, 0.5]},
                       "density": 2.7, "eos": "al", "strength": "al"},
        },
        "groups": {"flyer": ["flyer"], "target": ["target"]},
        "particles": {"spacing": 0.05},
        "smoothing": {"h_inp": 1.5, "h_vary": True},
        "control": {"max_time": 5.0e-6},
        "output": {
            "history": {"interval": 0.0},
            "probes": [{"name": "interface", "kind": "lagrangian", "position": [0.025, 0.225],
                        "variables": ["pressure", "sqrt_J2"]}],
            "snapshots": {"interval": 1.25e-6, "variables": ["pressure", "density"]},
            "restart": {"interval": 8.0e-7},
        },
    }
    return merge(spec, overrides)


def tiny_1d_spec(**overrides: Any) -> dict[str, Any]:
    """1D copper flyer rod (50 particles) hitting a copper target rod (100 particles), SI, fluid.

    Spacing 0.1 mm, ``max_time`` 1 us; history every step and an interface probe.
    """
    spec = {
        "title": "tiny 1D rod impact",
        "units": "si",
        "dimension": 1,
        "materials": {"eos": {"cu": dict(CU_EOS)}},
        "regions": {
            "flyer": {"shape": {"type": "box", "lower": [-0.005], "upper": [0.0]},
                      "density": 8930.0, "velocity": [500.0], "eos": "cu"},
            "target": {"shape": {"type": "box", "lower": [0.0], "upper": [0.01]},
                       "density": 8930.0, "eos": "cu"},
        },
        "particles": {"spacing": 1.0e-4},
        "control": {"max_time": 1.0e-6},
        "output": {"probes": [{"name": "interface", "position": [5.0e-5],
                               "variables": ["pressure", "density"]}]},
    }
    return merge(spec, overrides)


def write_spec(path: str | Path, spec: dict[str, Any]) -> Path:
    """Write `spec` as YAML to `path`; return the path."""
    path = Path(path)
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path
