"""Particle state and the time integrator (docs/model.md section 7).

``State`` holds every array a run needs, and nothing a scene does not use: the stress
arrays have zero rows in a fluid scene, the plastic strain has zero rows unless asked
for. ``Simulation`` advances a state with kick-drift-kick (velocity Verlet for x and v,
Heun's trapezoid for rho, e and S), one force evaluation per step. The rates of the last
evaluation are part of the state, so a state saved between steps restarts bit for bit.
"""

import time
from dataclasses import dataclass, fields
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange

from . import axisymmetry, correction, diagnostics, eos, forces, neighbours, ordering, strength
from .artificial_stress import artificial_stress
from .axisymmetry import SCALAR, TENSOR, VECTOR
from .coupling import NO_COUPLING, NSTATS
from .kernels import CUBIC_SPLINE, kernel_w
from .materials import SHEAR


@dataclass
class Numerics:
    """Numerical settings of a run (docs/model.md sections 2 and 7)."""

    dim: int
    spacing: float
    kernel: int = CUBIC_SPLINE
    alpha: float = 1.0
    beta: float = 2.0
    eps: float = 0.01
    cfl: float = 0.3
    force_factor: float = 0.25
    h_inp: float = 1.5
    h_vary: bool = True
    average_nn: int = 0
    sum_density: bool = False
    growth: float = 1.1
    max_velocity: float = np.inf
    min_dt: float = 0.0
    stress_epsilon: float = 0.0  # artificial stress coefficient; 0 is off
    stress_n: float = 4.0  # artificial stress exponent
    gradient_correction: bool = False  # (L_i + L_j)/2 grad W_ij of correction.py
    axisymmetric: bool = False  # 2D r-z about the y axis (axisymmetry.py)


@dataclass
class State:
    """Per-particle arrays and the clock. Arrays a scene does not need have zero rows."""

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    e: np.ndarray
    h: np.ndarray
    m: np.ndarray
    mat: np.ndarray
    S: np.ndarray
    eps_p: np.ndarray
    dv: np.ndarray
    drho: np.ndarray
    de: np.ndarray
    dS: np.ndarray
    grad: np.ndarray
    p: np.ndarray
    csq: np.ndarray
    nn: np.ndarray
    mumax: np.ndarray
    group: np.ndarray
    damage: np.ndarray
    stats: np.ndarray
    t: float = 0.0
    dt: float = 0.0
    step: int = 0
    eos_limited: int = 0

    @classmethod
    def create(cls, x, v, rho, e, m, mat, *, h, strength, keep_grad, track_plastic,
               group=None, ngroups=0, failure=False):
        """A state at rest in time with zeroed rates, sized for the physics in use.

        ``group`` (with ``ngroups`` >= 2) turns on the per-pair group bookkeeping;
        ``failure`` allocates the damage of the pmin failure model.
        """
        n, dim = x.shape
        ns = n if strength else 0
        grouped = group is not None and ngroups >= 2
        return cls(
            x=np.ascontiguousarray(x, dtype=np.float64), v=np.ascontiguousarray(v, dtype=np.float64),
            rho=np.asarray(rho, dtype=np.float64).copy(), e=np.asarray(e, dtype=np.float64).copy(),
            h=np.asarray(h, dtype=np.float64).copy(), m=np.asarray(m, dtype=np.float64).copy(),
            mat=np.asarray(mat, dtype=np.int64).copy(),
            S=np.zeros((ns, dim, dim)), eps_p=np.zeros(n if (strength and track_plastic) else 0),
            dv=np.zeros((n, dim)), drho=np.zeros(n), de=np.zeros(n), dS=np.zeros((ns, dim, dim)),
            grad=np.zeros((n if (strength or keep_grad) else 0, dim, dim)),
            p=np.zeros(n), csq=np.zeros(n), nn=np.zeros(n, dtype=np.int64), mumax=np.zeros(n),
            group=np.asarray(group, dtype=np.int64).copy() if grouped else np.zeros(0, np.int64),
            damage=np.zeros(n if failure else 0),
            stats=np.zeros((n if grouped else 0, max(ngroups, 1), NSTATS), dtype=np.int32),
        )

    def to_dict(self):
        """Plain dict of arrays and scalars (for restart files)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d):
        """Inverse of :meth:`to_dict`."""
        kw = {f.name: np.asarray(d[f.name]) for f in fields(cls)}
        kw.update(t=float(d["t"]), dt=float(d["dt"]), step=int(d["step"]),
                  eos_limited=int(d["eos_limited"]))
        return cls(**kw)

    @property
    def strength(self):
        return self.S.shape[0] > 0


class Rates(NamedTuple):
    """Where the pair loop writes: the state's own arrays, or in an axisymmetric run
    arrays with rows for the mirror images too (``Simulation._rates_for``)."""

    dv: np.ndarray
    drho: np.ndarray
    de: np.ndarray
    grad: np.ndarray | None
    hoop_sums: np.ndarray | None
    nn: np.ndarray
    mumax: np.ndarray
    stats: np.ndarray


@njit(cache=True, parallel=True)
def _axpy(y, a, x, out):
    """``out = y + a x`` elementwise over flat arrays."""
    for k in prange(y.shape[0]):
        out[k] = y[k] + a * x[k]


def _update(y, a, x, out):
    if y.size:
        _axpy(y.reshape(-1), a, x.reshape(-1), out.reshape(-1))


@njit(cache=True)
def _all_finite(a):
    for v in a.reshape(-1):
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True)
def _scan(x, v, rho, e, h, csq, mat, table, mumax, dv, alpha, beta, cfl, cf):
    """Time step candidate and health in one pass: (dt, max |v|, first non-finite index)."""
    n, dim = x.shape
    dt = np.inf
    vmax2 = 0.0
    bad = -1
    for i in range(n):
        ok = np.isfinite(rho[i]) and np.isfinite(e[i]) and np.isfinite(h[i])
        v2 = 0.0
        a2 = 0.0
        for d in range(dim):
            ok = ok and np.isfinite(x[i, d]) and np.isfinite(v[i, d]) and np.isfinite(dv[i, d])
            v2 += v[i, d] * v[i, d]
            a2 += dv[i, d] * dv[i, d]
        if not ok:
            if bad < 0:
                bad = i
            continue
        if v2 > vmax2:
            vmax2 = v2
        c = np.sqrt(csq[i])
        cs = np.sqrt(csq[i] + 4.0 * table[mat[i], SHEAR] / (3.0 * rho[i]))
        dti = cfl * h[i] / (cs + 1.2 * (alpha * c + beta * mumax[i]))
        if a2 > 0.0:
            dti = min(dti, cf * np.sqrt(h[i] / np.sqrt(a2)))
        dt = min(dt, dti)
    return dt, np.sqrt(vmax2), bad


@njit(cache=True, inline="always")
def _root(x, dim):
    """``x ** (1 / dim)`` (a square or cube root is several times faster than a power)."""
    if dim == 1:
        return x
    return np.sqrt(x) if dim == 2 else np.cbrt(x)


@njit(cache=True, parallel=True)
def _smoothing_from_density(m, rho, h_inp, dim, h):
    for i in prange(m.shape[0]):
        h[i] = h_inp * _root(m[i] / rho[i], dim)


#: ``average_nn`` keeps h within these multiples of the density law ``h_inp (m/rho)^(1/d)``,
#: so that a particle at a free surface or flung away cannot grow h without bound.
STEER_BOUNDS = (0.5, 2.0)


@njit(cache=True, parallel=True)
def _steer_smoothing(nn, target, m, rho, h_inp, dim, h):
    """Move h toward ``target`` neighbours: half the estimated change, at most 10 % a call,
    and within ``STEER_BOUNDS`` of the density law."""
    lo, hi = STEER_BOUNDS
    for i in prange(h.shape[0]):
        ratio = _root(target / max(nn[i], 1), dim)
        hn = h[i] * min(max(1.0 + 0.5 * (ratio - 1.0), 0.9), 1.1)
        h_rho = h_inp * _root(m[i] / rho[i], dim)
        h[i] = min(max(hn, lo * h_rho), hi * h_rho)


class Simulation:
    """Advances a :class:`State` under the equations of docs/model.md sections 2-4 and 7."""

    #: What the pair loop reads per particle (gathered into cell order by ``_pair_pass``).
    _PAIR_INPUTS = ("x", "v", "m", "rho", "h", "p", "c", "sig", "group", "damage", "R",
                    "rings")
    #: Those the pair loop takes as ``None`` when the scene lacks them (compiled out).
    _OPTIONAL = ("sig", "group", "damage", "R", "grad", "rings")
    #: How the pair inputs reflect across the axis of an axisymmetric run.
    _PARITY = {"x": VECTOR, "v": VECTOR, "sig": TENSOR, "R": TENSOR}

    def __init__(self, state, table, numerics, coupling=NO_COUPLING):
        """``coupling`` is the scene's ``PairCoupling`` (none: every pair has w = 1)."""
        assert state.x.shape[1] == numerics.dim
        self.table = np.ascontiguousarray(table, dtype=np.float64)
        self.coupling = coupling
        self.num = numerics
        self.status = None  # None while healthy, else the reason the run stopped
        self.criterion = None  # which check stopped it: non_finite, runaway, dt_collapse, ...
        self.broken = False  # True once the state holds non-finite values
        self.dt_candidate = np.inf
        self.vmax = 0.0
        self.timers = None  # {phase: seconds} when set to a dict (benchmarks); None: no clock
        self._adopt(state)

    def _adopt(self, state):
        self.state = state
        self._sig = np.zeros_like(state.S)
        self._c = np.zeros_like(state.csq)
        self._rho_sum = np.zeros_like(state.rho)
        self._half = {k: np.empty_like(getattr(state, k)) for k in self._integrated()}
        self._no_plastic = np.zeros(0)
        n, dim = state.x.shape
        num = self.num
        self._R = np.zeros((n if num.stress_epsilon > 0.0 else 0, dim, dim))
        self._L = np.zeros((n if num.gradient_correction else 0, dim, dim))  # in cell order
        self._ring = np.zeros(n if num.axisymmetric else 0)  # 2 pi r (axisymmetry.py)
        self._rings = np.zeros((n if num.axisymmetric else 0, 2))  # pair radius, 1 / r
        self._radius_table = (axisymmetry.pair_radius_table(num.kernel) if num.axisymmetric
                              else np.zeros(0))
        self._hoop = np.zeros(n if (num.axisymmetric and state.strength) else 0)
        w_dp = kernel_w(num.kernel, 1.0 / num.h_inp, 1.0, dim)  # W at one spacing, unit h
        self.astress = (float(num.stress_n), 1.0 / w_dp)
        self._sorted = {}  # cell-ordered copies of the pair loop's inputs, by name
        self._acc = np.empty((0, 0, 0))  # the pair loops' per-thread accumulators

    def _array(self, name):
        """A per-particle array of the pair loops by name; None for physics not in use."""
        own = {"c": self._c, "sig": self._sig, "R": self._R, "rings": self._rings}
        a = own[name] if name in own else getattr(self.state, name)
        if name == "damage" and not self.coupling.cut_damaged:
            return None
        return None if name in self._OPTIONAL and a.shape[0] == 0 else a

    def _inputs(self, mirror):
        """The pair loops' inputs by name. In an axisymmetric run (``mirror`` given) they
        are the planar sums' (rho and sigma times ``2 pi r``, axisymmetry.py) followed by
        the mirror images' rows."""
        inputs = {name: self._array(name) for name in self._PAIR_INPUTS}
        if mirror is None:
            return inputs
        ring = self._ring
        inputs["rho"] = self.state.rho * ring
        inputs["p"] = self.state.p * ring
        for name in ("sig", "R"):
            if inputs[name] is not None:
                inputs[name] = inputs[name] / ring[:, None, None]
        return {name: mirror.extend(a, self._PARITY.get(name, SCALAR))
                for name, a in inputs.items()}

    def _rates_for(self, n):
        """Where the pair loop writes for ``n`` particles and images: the state's arrays,
        or (images present) new ones that ``_pair_pass`` copies back."""
        s = self.state
        grad = self._array("grad")
        hoop_sums = np.empty((n, 2)) if self.num.axisymmetric else None
        if n == len(s.m):  # no images (a plane run, or no particle near the axis)
            return Rates(s.dv, s.drho, s.de, grad, hoop_sums, s.nn, s.mumax, s.stats)
        return Rates(np.empty((n, s.dv.shape[1])), np.empty(n), np.empty(n),
                     None if grad is None else np.empty((n,) + grad.shape[1:]), hoop_sums,
                     np.empty(n, dtype=s.nn.dtype), np.empty(n),
                     np.empty((n if s.stats.shape[0] else 0,) + s.stats.shape[1:], s.stats.dtype))

    def _pair_pass(self, cells, mirror):
        """``pair_rates`` on cell-ordered copies of its inputs (``ordering.py``); it writes
        the rates straight into the state's arrays, and in an axisymmetric run adds the
        hoop terms to the real particles' rates."""
        inputs = self._inputs(mirror)
        n = len(inputs["m"])
        order = cells[4]
        view = {}
        for name in self._PAIR_INPUTS:
            a = inputs[name]
            if a is None or ordering.rows(a, n) is None:
                view[name] = a
                continue
            buf = self._sorted.get(name)
            if buf is None or buf.shape != a.shape:  # the images' count varies
                buf = self._sorted[name] = np.empty_like(a)
            view[name] = buf
            ordering.gather(a.reshape(n, -1), order, view[name].reshape(n, -1))
        s, num = self.state, self.num
        L = None
        if num.gradient_correction:
            if self._L.shape[0] != n:
                self._L = np.zeros((n,) + self._L.shape[1:])
            L = self._L
            correction.correction_matrices(view["x"], view["m"], view["rho"], view["h"],
                                           num.kernel, *cells, L)
        out = self._rates_for(n)
        tensor = view["sig"] is not None or out.grad is not None
        ngroups = s.stats.shape[1] if view["group"] is not None else 0
        width = forces.columns(num.dim, tensor, out.hoop_sums is not None, ngroups)[-1]
        forces.pair_rates(view["x"], view["v"], view["m"], view["rho"], view["h"], view["p"],
                          view["c"], view["sig"], view["R"], L, view["rings"], view["group"],
                          view["damage"],
                          not num.sum_density, num.kernel, num.alpha, num.beta, num.eps,
                          *cells, self.coupling, self.astress, self._accumulators(n, width),
                          out.dv, out.drho, out.de, out.grad, out.hoop_sums, out.nn, out.mumax,
                          out.stats)
        if mirror is None:
            return
        real = len(s.m)
        for name, a in zip(Rates._fields, out):
            kept = getattr(s, name, None)  # the state's own array: written in place already
            if name not in ("drho", "hoop_sums") and a is not None and a is not kept \
                    and a.shape[0]:
                kept[...] = a[:real]
        axisymmetry.hoop_terms(self._ring, s.nn, out.hoop_sums[:real], s.v, s.rho, s.p, s.S,
                               s.damage, not num.sum_density, out.drho[:real], s.dv, s.de,
                               s.drho, self._hoop)

    def _accumulators(self, n, width):
        """The pair loops' accumulators (``forces.py``): one per thread, of ``n`` rows and at
        least ``width`` columns (kept between calls; regrown when the count changes)."""
        shape = (numba.get_num_threads(), n)
        if self._acc.shape[:2] != shape or self._acc.shape[2] < width:
            self._acc = np.empty(shape + (max(width, self._acc.shape[2]),))
        return self._acc

    def resume(self, state):
        """Continue from a state saved between steps (its rates are part of it)."""
        self._adopt(state)
        self._check()

    def _integrated(self):
        names = ["v", "e"]
        if not self.num.sum_density:
            names.append("rho")
        if self.state.strength:
            names.append("S")
        return names

    _rate_of = {"v": "dv", "e": "de", "rho": "drho", "S": "dS"}

    def _cells(self, mirror=None):
        """Cells of side h_max, half the largest support (see ``neighbours.py``), over the
        particles and their ``mirror`` images when given."""
        s = self.state
        if mirror is None:
            return neighbours.build_cells(s.x, s.h)
        return neighbours.build_cells(mirror.extend(s.x, VECTOR), mirror.extend(s.h, SCALAR))

    def _mirror(self):
        """An axisymmetric run's mirror images, its ring factors updated; else None."""
        if not self.num.axisymmetric:
            return None
        s = self.state
        axisymmetry.ring_factor(s.x, s.h, self._radius_table, self._ring, self._rings)
        return axisymmetry.Mirror(s.x, s.h)

    def planar_density(self):
        """The density of the planar sums: ``rho``, or ``eta = 2 pi r rho`` in an
        axisymmetric run (``m / eta`` is then a particle's area, as ``m / rho`` is its
        volume in the plane)."""
        s = self.state
        if not self.num.axisymmetric:
            return s.rho
        axisymmetry.ring_factor(s.x, s.h, self._radius_table, self._ring, self._rings)
        return s.rho * self._ring

    def _kernel_sum(self, cells=None, mirror=None):
        """``sum_j m_j W_ij`` into ``_rho_sum`` and the neighbour counts into the state:
        the density, or in an axisymmetric run ``eta`` (images included)."""
        s = self.state
        if cells is None:
            mirror = self._mirror()
            cells = self._cells(mirror)
        a = self._inputs(mirror)
        n = len(a["m"])
        rho_sum = self._rho_sum if n == len(s.m) else np.empty(n)
        nn = s.nn if n == len(s.m) else np.empty(n, dtype=s.nn.dtype)
        forces.kernel_sum(a["x"], a["v"], a["m"], a["h"], a["rho"], a["p"], a["sig"],
                          a["group"], a["damage"], self.num.kernel, *cells, self.coupling,
                          self._accumulators(n, 2), rho_sum, nn)
        if mirror is not None:
            self._rho_sum[:] = rho_sum[: len(s.m)] / self._ring
            s.nn[:] = nn[: len(s.m)]

    def initialise(self):
        """Settle h (for ``average_nn``), evaluate the rates at t = 0 and the first dt."""
        s, num = self.state, self.num
        if num.average_nn:
            for _ in range(30):
                self._kernel_sum()
                _steer_smoothing(s.nn, float(num.average_nn), s.m, self.planar_density(),
                                 num.h_inp, num.dim, s.h)
        self.evaluate()
        self._check(first=True)
        s.dt = self.dt_candidate

    def evaluate(self):
        """Rates of the current (predicted) state: P, c^2, dv, drho, de, dS, nn, mu."""
        s, num = self.state, self.num
        if num.h_vary and not num.average_nn:
            _smoothing_from_density(s.m, self.planar_density(), num.h_inp, num.dim, s.h)
        clock = self.timers is not None
        t0 = time.perf_counter() if clock else 0.0
        mirror = self._mirror()
        cells = self._cells(mirror)
        if clock:
            t0 = self._lap("neighbours", t0)
        if num.sum_density:
            self._kernel_sum(cells, mirror)
            s.rho[:] = self._rho_sum
        s.eos_limited += eos.evaluate_eos(s.rho, s.e, s.mat, self.table, s.p, s.csq, s.damage)
        if s.strength:
            strength.stress_over_rho2(s.S, s.p, s.rho, s.damage, self._sig)
        if self._R.shape[0]:
            artificial_stress(s.p, s.S, s.rho, num.stress_epsilon, self._R)
        np.sqrt(s.csq, out=self._c)
        if clock:
            t0 = self._lap("pointwise", t0)
        self._pair_pass(cells, mirror)
        if clock:
            self._lap("pairs", t0)
        if s.strength:
            strength.stress_rate(s.S, s.grad, s.mat, self.table, s.damage, self._hoop, s.dS)
        if num.average_nn:
            _steer_smoothing(s.nn, float(num.average_nn), s.m, self.planar_density(), num.h_inp,
                             num.dim, s.h)

    def nearest_neighbour_spacings(self, out):
        """Distance of each particle to its nearest neighbour, in local spacings
        ``(m / rho)^(1/dim)``, into ``out`` (the clumping check's measure)."""
        s = self.state
        cells = self._cells()  # h may have moved since the last pair pass
        diagnostics.closest_pair_fraction(s.x, s.m, self.planar_density(), s.h, *cells,
                                          self._accumulators(len(s.m), 1), out)

    def _lap(self, phase, t0):
        """Add the time since ``t0`` to ``phase``; return now."""
        t1 = time.perf_counter()
        self.timers[phase] = self.timers.get(phase, 0.0) + t1 - t0
        return t1

    def _check(self, first=False, base=None):
        """Health and the next dt; growth is limited relative to ``base`` (the last dt)."""
        s, num = self.state, self.num
        dt, self.vmax, bad = _scan(s.x, s.v, s.rho, s.e, s.h, s.csq, s.mat, self.table, s.mumax,
                                   s.dv, num.alpha, num.beta, num.cfl, num.force_factor)
        if bad >= 0:
            self.stop("non_finite", f"non-finite state at particle {bad}")
            self.broken = True
        elif self.vmax > num.max_velocity:
            self.stop("runaway", f"runaway velocity {self.vmax:.6g} > {num.max_velocity:.6g}")
        if not first:
            dt = min(dt, num.growth * (s.dt if base is None else base))
            if dt < num.min_dt:
                self.stop("dt_collapse", f"time step collapse: dt {dt:.6g} < {num.min_dt:.6g}")
        self.dt_candidate = dt

    def stop(self, criterion, reason):
        """Stop the run for ``reason``; the first failed check is the one kept."""
        if self.status is None:
            self.status, self.criterion = reason, criterion

    def step(self, t_end=np.inf):
        """One kick-drift-kick step, not past ``t_end``. Sets ``status`` on failure."""
        s = self.state
        planned = self.dt_candidate
        dt = min(planned, t_end - s.t)
        half = 0.5 * dt
        for name in self._integrated():
            _update(getattr(s, name), half, getattr(s, self._rate_of[name]), self._half[name])
        _update(s.x, dt, self._half["v"], s.x)
        if not _all_finite(s.x):  # no neighbour search on a broken state
            self.stop("non_finite", "non-finite positions")
            self.broken = True
            return
        if self.num.axisymmetric:  # a ring through the axis comes out on the other side
            axisymmetry.reflect(s.x, (self._half["v"], s.dv), (self._half.get("S", s.dS), s.dS))
        for name in self._integrated():
            _update(self._half[name], half, getattr(s, self._rate_of[name]), getattr(s, name))
        if s.strength:
            strength.radial_return(s.S, s.mat, self.table, s.damage, self._no_plastic)
        self.evaluate()
        for name in self._integrated():
            _update(self._half[name], half, getattr(s, self._rate_of[name]), getattr(s, name))
        if s.strength:
            strength.radial_return(s.S, s.mat, self.table, s.damage, s.eps_p)
        s.t = t_end if dt >= t_end - s.t else s.t + dt
        s.dt = dt
        s.step += 1
        self._check(base=planned)  # a step cut short to land on t_end is no collapse
