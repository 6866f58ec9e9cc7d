"""Weights outside [0, 1] (disconnect factors below 0 or above 1; docs/model.md section 5).

With ``weighting: stress_only`` such a weight multiplies the stress force and its work
only; the density, strain-rate, viscous and artificial-stress terms take it held in
[0, 1]. Both weightings conserve momentum and energy, and for factors in [0, 1] they are
the same run."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import sphstudy
from solver.simulation import Simulation
from sphstudy.runner.scene import build_scene
from sphstudy.study.expand import case_key
from sphstudy.verify.stability import StabilityMonitor
from tiny_specs import tiny_spec

STABILITY = Path(__file__).resolve().parents[1] / "studies" / "stability"


def _rates(f, weighting, viscosity=True, density_method="continuity"):
    """One evaluation of the tiny two-group scene stretched into tension (P < 0) with
    random velocities, so that pairs across the interface both open and approach."""
    spec = sphstudy.parse_spec(tiny_spec(
        coupling={"mode": "partial", "factor": f, "weighting": weighting},
        viscosity={"alpha": 1.0, "beta": 2.0} if viscosity else {"alpha": 0.0, "beta": 0.0},
        artificial_stress={"epsilon": 0.3, "n": 4}, density_method=density_method,
        output={"snapshots": {"variables": ["epsdot_equiv"]}}))
    scene = build_scene(spec)
    s = scene.state
    s.rho[:] = 0.995 * s.rho
    s.v[:] = 3.0e4 * (np.random.default_rng(7).random(s.v.shape) - 0.5)
    sim = Simulation(s, scene.table, scene.numerics, scene.coupling)
    sim.evaluate()
    return s


@pytest.mark.parametrize("weighting", ["stress_only", "every_term"])
@pytest.mark.parametrize("f", [-1.0, 2.0, 5.0])
def test_both_weightings_conserve_momentum_and_energy(f, weighting):
    s = _rates(f, weighting)
    assert s.stats[:, :, 1].sum() > 0  # pairs across the interface are in tension
    force = s.m[:, None] * s.dv
    assert np.abs(force.sum(axis=0)).max() < 1e-13 * np.abs(force).sum()
    power = s.m * (np.sum(s.v * s.dv, axis=1) + s.de)
    assert abs(power.sum()) < 1e-13 * np.abs(power).sum()


@pytest.mark.parametrize("f, held", [(5.0, 1.0), (2.0, 1.0), (-1.0, 0.0)])
def test_kinematic_terms_take_the_weight_held_in_the_unit_interval(f, held):
    """The continuity rate and the velocity gradient at f = 5 are those at f = 1 (w = 0),
    bit for bit; at f = -1 those at f = 0. Under ``every_term`` they are not."""
    clipped, edge, every = _rates(f, "stress_only"), _rates(held, "stress_only"), _rates(f, "every_term")
    np.testing.assert_array_equal(clipped.drho, edge.drho)
    np.testing.assert_array_equal(clipped.grad, edge.grad)
    assert not np.array_equal(every.drho, edge.drho)


def test_viscosity_and_artificial_stress_never_take_a_negative_weight():
    """Going from f = 1 to f = 5 adds -4 times the cross-group stress force in tension and
    nothing else: the change is the same with and without viscosity (which a negative
    weight would turn into anti-damping). Under ``every_term`` the viscosity changes too."""
    def change(weighting, viscosity):
        return _rates(5.0, weighting, viscosity).dv - _rates(1.0, weighting, viscosity).dv

    with_visc, without = change("stress_only", True), change("stress_only", False)
    scale = np.abs(with_visc).max()
    assert scale > 0.0
    np.testing.assert_allclose(with_visc, without, rtol=0, atol=1e-12 * scale)
    every = change("every_term", True) - change("every_term", False)
    assert np.abs(every).max() > 1e-6 * scale


def test_summation_density_takes_the_weight_held_in_the_unit_interval():
    np.testing.assert_array_equal(_rates(5.0, "stress_only", density_method="sum_mW").rho,
                                  _rates(1.0, "stress_only", density_method="sum_mW").rho)


def _key(f, weighting):
    return case_key(sphstudy.parse_spec(tiny_spec(
        coupling={"mode": "partial", "factor": f, "weighting": weighting})))


def test_factors_in_the_unit_interval_are_one_run_under_both_weightings():
    for f in (0.0, 0.3, 1.0):
        assert _key(f, "stress_only") == _key(f, "every_term")
    assert _key(2.0, "stress_only") != _key(2.0, "every_term")


def test_a_runaway_between_checks_is_measured_against_the_energy_before_it():
    """The energy error is taken over the energy in play at the earlier checks: a jump
    of the kinetic energy by 150 between two checks reads as an error near 149, not as
    the 0.99 its own energy would dilute it to."""
    state = SimpleNamespace(m=np.ones(4), v=np.ones((4, 1)), e=np.zeros(4), step=0, eos_limited=0)
    sim = SimpleNamespace(state=state, status=None, reasons=[])
    sim.stop = lambda criterion, reason: sim.reasons.append(criterion)
    control = SimpleNamespace(energy_tolerance=0.01, min_distance=0.0, check_every=1,
                              clump_fraction=0.01)
    monitor = StabilityMonitor(control, sim)
    state.v *= np.sqrt(150.0)
    state.step = 1
    monitor.check(sim)
    assert sim.reasons == ["energy"]
    assert monitor.max_energy_error == pytest.approx(149.0)


def _copper(**coupling):
    data = yaml.safe_load((STABILITY / "copper_blocks.yaml").read_text())
    data["coupling"].update(coupling)
    return sphstudy.run(sphstudy.parse_spec(data)).attrs


def test_copper_blocks_at_factor_5_hold_with_stress_only():
    """The survey's copper scene at f = 5 (w = -4): stable, energy kept to 1e-3."""
    a = _copper(factor=5.0)
    assert a["classification"] == "stable", a["classification"]
    assert a["max_energy_error"] < 1e-3


def test_an_unstable_run_reports_its_final_energy_error():
    """The separation criterion at f = 5 multiplies compressive stresses of opening pairs
    by -4 (an attraction) and runs away under either weighting; the recorded error is the
    final state's, above the tolerance."""
    a = _copper(factor=5.0, tension="separation")
    assert a["unstable_criterion"] == "energy"
    assert a["max_energy_error"] > 0.01
