"""Output handlers hung off the run loop: history, probes and snapshots.

Each keeps its own cadence (in simulated time) and its samples in memory, is pickled
whole into restart dumps, and turns itself into an ``xarray.Dataset`` with units and
long names at the end. The time loop only calls :meth:`Recorders.sample`.
"""

import numpy as np
import xarray as xr

from solver import CROSS, CUT, PAIR_COUNTS, derived, diagnostics

from ..units import unit
from ..variables import HISTORY, INTERFACE, PARTICLE

AXES = ("x", "y", "z")


class Cadence:
    """Decides when a sample is due: every ``interval`` of simulated time (0: every step)."""

    def __init__(self, interval):
        self.interval = interval
        self.next = 0.0

    def due(self, t, force=False):
        if force:
            return True
        if self.interval is None or t < self.next:
            return False
        return True

    def taken(self, t):
        if self.interval:
            self.next = (np.floor(t / self.interval + 1e-9) + 1.0) * self.interval


class Columns:
    """Records of equal-shaped values, stored column-wise in arrays that grow by doubling.

    Appending is amortised O(1) and a restart dump pickles a few arrays, not thousands
    of small records.
    """

    def __init__(self):
        self.n = 0
        self.data = {}

    def append(self, record):
        if not self.data:
            self.data = {k: np.empty((64, *np.shape(v)), dtype=np.asarray(v).dtype)
                         for k, v in record.items()}
        if self.n == len(next(iter(self.data.values()))):
            self.data = {k: np.concatenate([a, np.empty_like(a)]) for k, a in self.data.items()}
        for k, v in record.items():
            self.data[k][self.n] = v
        self.n += 1

    def last(self, key):
        return self.data[key][self.n - 1] if self.n else None

    def __getitem__(self, key):
        return self.data[key][: self.n]


def _attrs(table, name, system):
    return table[name].attrs(system)


def _functions(names):
    """Output name -> its ``solver.derived`` function, for ``particle_variables``."""
    return {name: PARTICLE[name].compute for name in names}


class History:
    """Totals and per-region sums (docs/model.md section 9), plus wall time and EOS-limit count."""

    def __init__(self, interval, nregion, interfaces=None):
        self.cadence = Cadence(interval)
        self.nregion = nregion
        self.interfaces = interfaces
        self.rows = Columns()

    def sample(self, sim, wall, force):
        s = sim.state
        if not self.cadence.due(s.t, force) or self.rows.last("step") == s.step:
            return
        row = diagnostics.history_row(s, self.nregion)
        row["wall_time"] = wall
        row["eos_limited"] = s.eos_limited
        if self.interfaces is not None:
            row.update(self.interfaces.measure(s))
        self.rows.append(row)
        self.cadence.taken(s.t)

    def dataset(self, scene, system):
        dim = scene.numerics.dim
        dims = {0: ("time",), 1: ("time", "axis"), 2: ("time", "region", "axis")}
        data = {}
        for name in HISTORY:
            values = self.rows[name]
            if name.startswith("region_"):
                d = ("time", "region") if values.ndim == 2 else dims[2]
            else:
                d = dims[values.ndim - 1]
            data[name] = xr.Variable(d, values, _attrs(HISTORY, name, system))
        coords = {
            "time": ("time", self.rows["time"],
                     {"units": unit(system, "time"), "long_name": "simulated time"}),
            "region": ("region", np.array(scene.region_names)),
            "axis": ("axis", np.array(AXES[:dim])),
        }
        if self.interfaces is not None:
            for name in INTERFACE:
                values = self.rows[name]
                d = ("time", "group", "axis") if name.startswith("group_") else (
                    ("time", "group_pair", "count")[: values.ndim])
                data[name] = xr.Variable(d, values, _attrs(INTERFACE, name, system))
            coords["group"] = ("group", np.array(scene.group_names))
            coords["group_pair"] = ("group_pair", np.array(self.interfaces.names))
            coords["count"] = ("count", np.array(PAIR_COUNTS))
        return xr.Dataset(data, coords=coords)


class Interfaces:
    """Numbers that make coupled, partial and disconnected runs comparable, per group pair.

    The facing particles of groups a and b are those with a neighbour in the other group
    at t = 0. Their gap is the mean, over both sides, of the distance from a facing
    particle to the nearest facing particle across, minus its value at t = 0; the
    centre-of-mass separation is the change of the distance between the groups' centres
    of mass. Pair counts come from the last force evaluation; the coupled fraction is the
    cross-group neighbour pairs not cut (w != 0), relative to the pairs at t = 0.
    """

    def __init__(self, state, ngroups, names):
        self.ngroups = ngroups
        self.pairs = [(a, b) for a in range(ngroups) for b in range(a + 1, ngroups)]
        self.names = [f"{names[a]}-{names[b]}" for a, b in self.pairs]
        cross = state.stats[:, :, CROSS] > 0
        self.facing = [(np.nonzero((state.group == a) & cross[:, b])[0],
                        np.nonzero((state.group == b) & cross[:, a])[0]) for a, b in self.pairs]
        self.gap0, self.dist0, self.pairs0 = 0.0, 0.0, None
        first = self.measure(state)
        self.gap0, self.dist0 = first["interface_gap"], first["com_distance"]
        self.pairs0 = np.maximum(first["interface_pairs"][:, CROSS], 1)

    def _gap(self, x, fa, fb):
        if len(fa) == 0 or len(fb) == 0:
            return np.nan
        na, nb = len(fa), len(fb)
        return (na * diagnostics.mean_nearest_distance(x, fa, fb)
                + nb * diagnostics.mean_nearest_distance(x, fb, fa)) / (na + nb)

    def _mean(self, s, values):
        sums = np.array([(s.m[s.group == g, None] * values[s.group == g]).sum(axis=0)
                         for g in range(self.ngroups)])
        mass = np.array([s.m[s.group == g].sum() for g in range(self.ngroups)])
        return sums / mass[:, None]

    def measure(self, s):
        com = self._mean(s, s.x)
        dist = np.array([np.linalg.norm(com[a] - com[b]) for a, b in self.pairs])
        counts = np.array([diagnostics.group_pair_counts(s.stats, s.group, a, b)
                           for a, b in self.pairs])
        gap = np.array([self._gap(s.x, fa, fb) for fa, fb in self.facing])
        pairs0 = counts[:, CROSS] if self.pairs0 is None else self.pairs0
        return {
            "group_center_of_mass": com,
            "group_velocity": self._mean(s, s.v),
            "interface_gap": gap - self.gap0,
            "com_distance": dist,
            "com_separation": dist - self.dist0,
            "interface_pairs": counts,
            "interface_coupled_fraction": (counts[:, CROSS] - counts[:, CUT]) / pairs0,
        }


class Probe:
    """Variables at a point over time: following a particle, or interpolated at a fixed point."""

    def __init__(self, spec_probe, scene, interval):
        self.name = spec_probe.name
        self.kind = spec_probe.kind
        self.variables = list(spec_probe.variables)
        self.position = np.array(spec_probe.position[: scene.numerics.dim], dtype=float)
        self.particle = diagnostics.nearest_particle(scene.state.x, self.position)
        self.cadence = Cadence(interval)
        self.samples = Columns()

    def _values(self, sim):
        s = sim.state
        if self.kind == "lagrangian":
            vals = derived.particle_variables(s, sim.table, _functions(self.variables), [self.particle])
            return {k: v[0] for k, v in vals.items()}
        every = derived.particle_variables(s, sim.table, _functions(self.variables),
                                            np.arange(len(s.m)))
        columns = [np.reshape(every[k], (len(s.m), -1)) for k in self.variables]
        out = diagnostics.interpolate(s.x, s.m, s.rho, s.h, np.column_stack(columns),
                                      self.position, sim.num.kernel)
        result, k0 = {}, 0
        for name, col in zip(self.variables, columns):
            width = col.shape[1]
            result[name] = out[k0:k0 + width] if width > 1 else out[k0]
            k0 += width
        return result

    def sample(self, sim, wall, force):
        s = sim.state
        if not self.cadence.due(s.t, force) or self.samples.last("step") == s.step:
            return
        self.samples.append({"time": s.t, "step": s.step, **self._values(sim)})
        self.cadence.taken(s.t)

    def dataset(self, scene, system):
        data = {}
        for name in self.variables:
            values = self.samples[name]
            d = ("time", "component") if values.ndim == 2 else ("time",)
            data[name] = xr.Variable(d, values, _attrs(PARTICLE, name, system))
        coords = {"time": ("time", self.samples["time"],
                           {"units": unit(system, "time"), "long_name": "simulated time"})}
        if "stressd" in self.variables:
            coords["component"] = ("component", np.array(derived.STRESS_COMPONENTS))
        attrs = {"kind": self.kind, "position": self.position}
        if self.kind == "lagrangian":
            attrs["particle"] = self.particle
        return xr.Dataset(data, coords=coords, attrs=attrs)


class Snapshots:
    """Per-particle fields at intervals: positions, velocity and the requested variables."""

    def __init__(self, interval, variables):
        self.cadence = Cadence(interval)
        self.variables = list(variables)
        self.frames = []

    def sample(self, sim, wall, force):
        s = sim.state
        if not self.cadence.due(s.t, force) or (self.frames and self.frames[-1]["step"] == s.step):
            return
        frame = derived.particle_variables(s, sim.table, _functions(self.variables),
                                           np.arange(len(s.m)))
        frame.update(time=s.t, step=s.step, position=s.x.copy(), velocity=s.v.copy())
        self.frames.append(frame)
        self.cadence.taken(s.t)

    def dataset(self, scene, system):
        dim = scene.numerics.dim
        data = {}
        for name in ["position", "velocity", *self.variables]:
            values = np.array([f[name] for f in self.frames])
            if values.ndim == 3:
                d = ("time", "particle", "axis" if name in ("position", "velocity") else "component")
            else:
                d = ("time", "particle")
            data[name] = xr.Variable(d, values, _attrs(PARTICLE, name, system))
        region = scene.state.mat.astype(np.int32)
        data["region"] = xr.Variable(("particle",), region, {
            **_attrs(PARTICLE, "region", system), "flag_values": np.arange(len(scene.region_names)),
            "flag_meanings": " ".join(scene.region_names)})
        data["group"] = xr.Variable(("particle",), scene.region_group[region].astype(np.int32), {
            **_attrs(PARTICLE, "group", system), "flag_meanings": " ".join(scene.group_names)})
        coords = {
            "time": ("time", np.array([f["time"] for f in self.frames]),
                     {"units": unit(system, "time"), "long_name": "simulated time"}),
            "step": ("time", np.array([f["step"] for f in self.frames])),
            "axis": ("axis", np.array(AXES[:dim])),
        }
        if "stressd" in self.variables:
            coords["component"] = ("component", np.array(derived.STRESS_COMPONENTS))
        return xr.Dataset(data, coords=coords)


class Recorders:
    """All output handlers of a run, sampled together after each step."""

    def __init__(self, spec, scene):
        out = spec.output
        ngroups = len(scene.group_names)
        interfaces = (Interfaces(scene.state, ngroups, scene.group_names)
                      if scene.state.stats.shape[0] else None)
        self.history = History(out.history.interval, len(scene.region_names), interfaces)
        self.probes = [Probe(p, scene, out.history.interval) for p in out.probes]
        self.snapshots = Snapshots(out.snapshots.interval, out.snapshots.variables)

    def sample(self, sim, wall, force=False):
        self.history.sample(sim, wall, force)
        for probe in self.probes:
            probe.sample(sim, wall, force)
        self.snapshots.sample(sim, wall, force)
