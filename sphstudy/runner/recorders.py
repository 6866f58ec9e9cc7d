"""Output handlers hung off the run loop: history, probes and snapshots.

Each keeps its own cadence (in simulated time) and appends its samples to its group of
the result file (``output.Series``) as it takes them, so nothing grows with the length
of the run. The time loop only calls :meth:`Recorders.sample`; a restart dump holds
:meth:`Recorders.state` (cadences, records written, interface data), small and fixed.
"""

import numpy as np

from solver import CROSS, CUT, derived, diagnostics

from ..variables import PARTICLE, mirror_sign
from .restart import section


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


def _functions(names):
    """Output name -> its ``solver.derived`` function, for ``particle_variables``."""
    return {name: PARTICLE[name].compute for name in names}


class _Handler:
    """A cadence and the file series it appends to; :meth:`sample` takes due samples."""

    def __init__(self, series, interval):
        self.series = series
        self.cadence = Cadence(interval)

    def sample(self, sim, wall, force):
        s = sim.state
        if self.cadence.due(s.t, force):
            self.series.append(self._record(sim, wall))
            self.cadence.taken(s.t)

    def state(self):
        return {"next": self.cadence.next, **self.series.state()}

    def resume(self, saved):
        self.cadence.next = float(saved["next"])
        self.series.resume(saved)


class History(_Handler):
    """Totals and per-region sums (docs/model.md section 9), plus wall time and EOS-limit count."""

    def __init__(self, series, interval, nregion, interfaces=None):
        super().__init__(series, interval)
        self.nregion = nregion
        self.interfaces = interfaces

    def _record(self, sim, wall):
        s = sim.state
        row = diagnostics.history_row(s, self.nregion, sim.num.axisymmetric)
        row["wall_time"] = wall
        row["eos_limited"] = s.eos_limited
        if self.interfaces is not None:
            row.update(self.interfaces.measure(s))
        return row


class Interfaces:
    """Numbers that make coupled, partial and disconnected runs comparable, per group pair.

    The facing particles of groups a and b are those with a neighbour in the other group
    at t = 0. Their gap is the mean, over both sides, of the distance from a facing
    particle to the nearest facing particle across, minus its value at t = 0; the
    centre-of-mass separation is the change of the distance between the groups' centres
    of mass. Pair counts come from the last force evaluation; the coupled fraction is the
    cross-group neighbour pairs not cut (w != 0), relative to the pairs at t = 0.
    """

    def __init__(self, state, ngroups, names, saved=None, axisymmetric=False):
        """Facing particles and t = 0 values from ``state`` after the first evaluation, or
        from ``saved`` (:meth:`state` of the run being resumed). ``axisymmetric``: the
        centres of mass and velocities have no radial part (:meth:`_mean`)."""
        self.ngroups = ngroups
        self.axisymmetric = axisymmetric
        # a run never changes groups or masses: each group's particles, and the masses
        # that weigh its means (one matrix product per mean, not a mask per group)
        self.members = [np.nonzero(state.group == g)[0] for g in range(ngroups)]
        self.weights = np.zeros((ngroups, len(state.m)))
        for g, idx in enumerate(self.members):
            self.weights[g, idx] = state.m[idx] / state.m[idx].sum()
        self.pairs = [(a, b) for a in range(ngroups) for b in range(a + 1, ngroups)]
        self.names = [f"{names[a]}-{names[b]}" for a, b in self.pairs]
        if saved is not None:
            self.facing = [(saved[f"facing.{k}.a"], saved[f"facing.{k}.b"])
                           for k in range(len(self.pairs))]
            self.gap0, self.dist0, self.pairs0 = saved["gap0"], saved["dist0"], saved["pairs0"]
            return
        cross = state.stats[:, :, CROSS] > 0
        self.facing = [(np.nonzero((state.group == a) & cross[:, b])[0],
                        np.nonzero((state.group == b) & cross[:, a])[0]) for a, b in self.pairs]
        self.gap0, self.dist0, self.pairs0 = 0.0, 0.0, None
        first = self.measure(state)
        self.gap0, self.dist0 = first["interface_gap"], first["com_distance"]
        self.pairs0 = np.maximum(first["interface_pairs"][:, CROSS], 1)

    def state(self):
        """The fixed data, for restart dumps."""
        out = {"gap0": self.gap0, "dist0": self.dist0, "pairs0": self.pairs0}
        for k, (fa, fb) in enumerate(self.facing):
            out[f"facing.{k}.a"], out[f"facing.{k}.b"] = fa, fb
        return out

    def _gap(self, x, fa, fb):
        if len(fa) == 0 or len(fb) == 0:
            return np.nan
        na, nb = len(fa), len(fb)
        return (na * diagnostics.mean_nearest_distance(x, fa, fb)
                + nb * diagnostics.mean_nearest_distance(x, fb, fa)) / (na + nb)

    def _mean(self, s, values):
        """Mass-weighted mean per group (radial components 0 in an axisymmetric run, as
        for the bodies of revolution)."""
        mean = self.weights @ values
        if self.axisymmetric:
            mean[:, 0] = 0.0
        return mean

    def measure(self, s):
        com = self._mean(s, s.x)
        dist = np.array([np.linalg.norm(com[a] - com[b]) for a, b in self.pairs])
        counts = np.array([diagnostics.group_pair_counts(s.stats, self.members[a], b)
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


class Probe(_Handler):
    """Variables at a point over time: following a particle, or interpolated at a fixed point.

    An Eulerian probe also records ``neighbours``, the particles whose support reaches
    it; where there are none (the material has moved away) its values are NaN, and the
    run's summary carries a warning from the first such time on (:meth:`warnings`).
    """

    def __init__(self, spec_probe, scene, results, interval):
        self.name = spec_probe.name
        self.kind = spec_probe.kind
        self.variables = list(spec_probe.variables)
        self.position = np.array(spec_probe.position[: scene.numerics.dim], dtype=float)
        # the particle nearest the point at t = 0: the scene's positions, so a resumed run
        # finds the same one
        self.particle = diagnostics.nearest_particle(scene.state.x, self.position)
        self.lost_at, self.lost = np.nan, 0  # first time without neighbours; records so
        labels = {"stressd": derived.stress_components(scene.numerics.dim)}
        self.signs = np.array([mirror_sign(c) for v in self.variables
                               for c in labels.get(v, [None])])
        attrs = {"kind": self.kind, "position": self.position}
        if self.kind == "lagrangian":
            attrs["particle"] = self.particle
        super().__init__(results.probe(spec_probe.name, attrs, self.variables,
                                       scene.numerics.dim), interval)

    def _record(self, sim, wall):
        s = sim.state
        if self.kind == "lagrangian":
            vals = derived.particle_variables(s, sim.table, _functions(self.variables), [self.particle])
            return {"time": s.t, **{k: v[0] for k, v in vals.items()}}
        every = derived.particle_variables(s, sim.table, _functions(self.variables),
                                            np.arange(len(s.m)))
        columns = [np.reshape(every[k], (len(s.m), -1)) for k in self.variables]
        out, count = self._interpolate(sim, np.column_stack(columns))
        if count == 0:
            self.lost += 1
            if np.isnan(self.lost_at):
                self.lost_at = s.t
        record, k0 = {"time": s.t, "neighbours": np.int32(count)}, 0
        for name, col in zip(self.variables, columns):
            width = col.shape[1]
            record[name] = out[k0:k0 + width] if width > 1 else out[k0]
            k0 += width
        return record

    def _interpolate(self, sim, values):
        """The SPH estimate at the probe's point (``diagnostics.interpolate``). In an
        axisymmetric run the kernel there also reaches the particles' mirror images
        across the axis: their share is the estimate at the mirrored point, with the
        components odd in r turned (``mirror_sign``)."""
        s, kernel = sim.state, sim.num.kernel
        rho = sim.planar_density()  # m / rho is a particle's measure in the plane
        out, count = diagnostics.interpolate(s.x, s.m, rho, s.h, values, self.position, kernel)
        if not sim.num.axisymmetric:
            return out, count
        image, seen = diagnostics.interpolate(s.x, s.m, rho, s.h, values,
                                              self.position * [-1.0, 1.0], kernel)
        if count == 0:  # NaN where no image reaches it either
            return image * self.signs, seen
        return (out + image * self.signs, count + seen) if seen else (out, count)

    def warnings(self):
        if not self.lost:
            return []
        return [f"probe {self.name!r}: no particle reaches {list(self.position)} from "
                f"t = {self.lost_at:.6g} on ({self.lost} records); its values there are NaN, "
                "with neighbours = 0"]

    def state(self):
        return {**super().state(), "lost_at": self.lost_at, "lost": self.lost}

    def resume(self, saved):
        super().resume(saved)
        self.lost_at, self.lost = float(saved["lost_at"]), int(saved["lost"])


class Snapshots(_Handler):
    """Per-particle fields at intervals: positions, velocity and the requested variables."""

    def __init__(self, series, interval, variables):
        super().__init__(series, interval)
        self.variables = list(variables)

    def _record(self, sim, wall):
        s = sim.state
        frame = derived.particle_variables(s, sim.table, _functions(self.variables),
                                           np.arange(len(s.m)))
        return {"time": s.t, "step": s.step, "position": s.x, "velocity": s.v, **frame}


class Recorders:
    """All output handlers of a run, sampled together after each step.

    ``saved`` (a restart dump's :meth:`state`) resumes them where the dumped run was.
    """

    def __init__(self, spec, scene, results, saved=None):
        out = spec.output
        self.results = results
        interfaces = None
        if scene.state.stats.shape[0]:
            interfaces = Interfaces(scene.state, len(scene.group_names), scene.group_names,
                                    None if saved is None else section(saved, "interfaces"),
                                    scene.numerics.axisymmetric)
        pairs = None if interfaces is None else interfaces.names
        self.history = History(results.history(scene, pairs), out.history.interval,
                               len(scene.region_names), interfaces)
        self.probes = {p.name: Probe(p, scene, results, out.history.interval)
                       for p in out.probes}
        self.snapshots = Snapshots(results.snapshots(scene, out.snapshots.variables),
                                   out.snapshots.interval, out.snapshots.variables)
        if saved is not None:
            for name, handler in self._handlers():
                handler.resume(section(saved, name))

    def _handlers(self):
        yield "history", self.history
        for name, probe in self.probes.items():
            yield f"probe.{name}", probe
        yield "snapshots", self.snapshots

    def sample(self, sim, wall, force=False):
        for _, handler in self._handlers():
            handler.sample(sim, wall, force)
        self.results.sync()  # once for all that was written

    def sync(self):
        """Sync what was written to the file (buffered records stay buffered)."""
        self.results.sync()

    def warnings(self):
        """What the user should know about the outputs (a probe left without particles)."""
        return [line for probe in self.probes.values() for line in probe.warnings()]

    def state(self):
        """Flat name -> number or array: where each handler is, and the interface data."""
        out = {f"{name}.{k}": v for name, handler in self._handlers()
               for k, v in handler.state().items()}
        if self.history.interfaces is not None:
            out.update({f"interfaces.{k}": v for k, v in self.history.interfaces.state().items()})
        return out
