"""Stability checks of a run and its classification (``stable`` or ``unstable: <reason>``).

The solver itself stops a run on non-finite values, runaway velocity and time-step
collapse (``Simulation._check``, every step). This module adds, between steps:

* ``eos_singularity`` -- the EOS had to hold eta below the Hugoniot singularity
  ``s eta = 1`` (every step; docs/model.md section 3);
* ``energy`` -- ``|E(t) - E(0)|`` over the largest ``KE + |IE|`` seen at the earlier
  checks (the energy in play: a body released from rest starts with none) above
  ``control.energy_tolerance``. The earlier checks, not this one: a runaway's own
  energy would otherwise dilute its error (a 150-fold kinetic energy jump read 0.0116
  for a total energy 3.8 times the initial one);
* ``clumping`` -- more than ``control.clump_fraction`` of the particles have a neighbour
  nearer than ``control.min_distance`` local spacings (``(m / rho)^(1/dim)``): the mark
  of the pairing and tensile instabilities. A fraction, not the single closest pair,
  because a few close pairs where two bodies meet or in a small spalled fragment are
  not an instability of the calculation (the closest pair is recorded all the same);

the last two every ``control.check_every`` steps (and at the end). The first failed check
stops the run; its step and time are recorded. The extreme values seen are kept either
way, so a stable run says how close it came.
"""

import numpy as np

#: Every criterion a case is classified by, in the order of the stability map.
CRITERIA = ("non_finite", "runaway", "dt_collapse", "eos_singularity", "energy", "clumping")


def _energies(s):
    """Kinetic and internal energy."""
    return float(np.sum(0.5 * s.m * np.sum(s.v * s.v, axis=1))), float(np.sum(s.m * s.e))


class StabilityMonitor:
    """Runs the checks above on a :class:`solver.simulation.Simulation` between steps."""

    def __init__(self, control, sim):
        s = sim.state
        self.energy_tolerance = control.energy_tolerance
        self.min_distance = control.min_distance
        self.every = control.check_every
        ke, ie = _energies(s)
        self.energy0 = ke + ie
        self.scale = ke + abs(ie)  # grows to the largest KE + |IE| seen
        self.max_energy_error = 0.0
        self.clump_fraction = control.clump_fraction
        self.closest = np.inf  # smallest closest-pair distance seen, in local spacings
        self.max_clumped = 0.0  # largest fraction of particles in a close pair seen
        self._fraction = np.empty(len(s.m))

    #: The numbers a resumed run needs to go on checking as if it had not stopped.
    _SAVED = ("energy0", "scale", "max_energy_error", "closest", "max_clumped")

    def state(self):
        """The monitor's running numbers, for restart dumps."""
        return {name: getattr(self, name) for name in self._SAVED}

    def restore(self, saved):
        """Continue from :meth:`state` of a dumped run."""
        for name in self._SAVED:
            setattr(self, name, float(saved[name]))

    def check(self, sim, force=False):
        """Run the due checks; stop ``sim`` (``sim.stop``) at the first that fails."""
        s = sim.state
        if s.eos_limited:
            sim.stop("eos_singularity", f"EOS singularity reached: eta held below s eta = 1 "
                                        f"({s.eos_limited} particle evaluations)")
        if not (force or s.step % self.every == 0):
            return
        ke, ie = _energies(s)
        scale = self.scale if self.scale > 0.0 else ke + abs(ie)
        error = abs(ke + ie - self.energy0) / scale if scale > 0.0 else 0.0
        self.scale = max(self.scale, ke + abs(ie))
        self.max_energy_error = max(self.max_energy_error, error)
        if error > self.energy_tolerance:
            sim.stop("energy", f"energy error {error:.3g} > tolerance {self.energy_tolerance:g}")
        if self.min_distance > 0.0 and len(s.m) > 1:
            sim.nearest_neighbour_spacings(self._fraction)
            self.closest = min(self.closest, float(self._fraction.min()))
            clumped = np.count_nonzero(self._fraction < self.min_distance) / len(s.m)
            self.max_clumped = max(self.max_clumped, clumped)
            if clumped > self.clump_fraction:
                sim.stop("clumping", f"clumping: {clumped:.3g} of the particles have a "
                                     f"neighbour nearer than {self.min_distance:g} spacings "
                                     f"(> {self.clump_fraction:g})")

    def summary(self, sim):
        """The classification and the measures behind it, for the result's attributes."""
        s = sim.state
        stable = sim.status is None
        return {
            "classification": "stable" if stable else
                              f"unstable: {sim.status} (step {s.step}, t = {s.t:.6g})",
            "unstable_criterion": "" if stable else sim.criterion,
            "detected_step": -1 if stable else s.step,
            "detected_time": np.nan if stable else s.t,
            "max_energy_error": self.max_energy_error,
            "closest_pair": self.closest,
            "max_clumped_fraction": self.max_clumped,
        }
