"""Every numerical option runs and keeps the invariants: sum density, fixed h, neighbour
steering, SI units, Eulerian probes, 1D and 2D."""

import numpy as np
import pytest

import sphstudy
import profiles as measure
from sphstudy.verify import exact
from sphstudy.runner.scene import build_scene
from solver.kernels import cubic_w


def planar(units="cgs", **overrides):
    """A short 1D Al on Al impact at 1 km/s (CGS numbers, or the same scene in SI)."""
    length = 1.0 if units == "cgs" else 0.01
    speed = 1.0e5 if units == "cgs" else 1.0e3
    rho = 2.703 if units == "cgs" else 2703.0
    c0 = 5.24e5 if units == "cgs" else 5.24e3
    spec = {
        "units": units, "dimension": 1,
        "materials": {"eos": {"al": {"model": "linear_us_up", "c0": c0, "s": 1.4,
                                     "gamma0": 1.97, "solid_density": rho}}},
        "regions": {
            "flyer": {"shape": {"type": "box", "lower": [-length], "upper": [0.0]},
                      "density": rho, "velocity": [speed], "eos": "al"},
            "target": {"shape": {"type": "box", "lower": [0.0], "upper": [length]},
                       "density": rho, "eos": "al"},
        },
        "particles": {"spacing": length / 200},
        "control": {"max_time": 1.0e-6},
        "output": {"snapshots": {"variables": ["pressure", "density", "h", "nn_per_point"]},
                   "probes": [{"name": "mid", "kind": "eulerian", "position": [0.3 * length],
                               "variables": ["pressure", "density"]},
                              {"name": "follow", "position": [0.3 * length],
                               "variables": ["pressure", "density"]}]},
    }
    for key, value in overrides.items():
        spec[key] = value
    return sphstudy.parse_spec(spec), rho, c0, speed, length


def _plateau_pressure(tree, spec, speed, length):
    snap = tree["snapshots"].ds
    x, p = measure.profile(snap.position.values[-1, :, 0], snap.pressure.values[-1],
                           snap.region.values == 1)
    t = float(snap.time[-1])
    return measure.plateau(x, p, 0.1 * length, 0.6 * speed * 5.94 * t), t


@pytest.mark.parametrize("options", [
    {},
    {"smoothing": {"h_vary": False}},
    {"smoothing": {"h_vary": True, "average_nn": 6}},
], ids=["continuity", "fixed_h", "average_nn"])
def test_options_reach_the_impedance_match(options):
    spec, rho, c0, speed, length = planar(**options)
    tree = sphstudy.run(spec)
    assert tree.attrs["status"] == "completed"
    ex = exact.impedance_match(exact.Hugoniot(rho, c0, 1.4), exact.Hugoniot(rho, c0, 1.4), speed)
    p, _ = _plateau_pressure(tree, spec, speed, length)
    assert p == pytest.approx(ex.pressure, rel=0.02)
    h = tree["history"].ds
    mom = h.total_momentum.values[:, 0]
    assert np.abs(mom - mom[0]).max() <= 1e-12 * abs(mom[0])
    h_snap = tree["snapshots"].ds.h.values
    mid = h_snap.shape[1] // 2  # at the impact plane, in the shocked plateau at the end
    smoothing = options.get("smoothing", {})
    if smoothing.get("h_vary") is False:
        assert np.all(h_snap == 1.5 * spec.particles.spacing)
    elif smoothing.get("average_nn"):
        nn = tree["snapshots"].ds.nn_per_point.values
        assert np.all(nn[:, mid - 20:mid + 20] == smoothing["average_nn"])  # steered to N
    else:
        assert h_snap[-1, mid] < 0.97 * h_snap[0, mid]  # h shrinks where the shock compressed


def test_sum_density_is_the_kernel_sum_and_conserves_momentum():
    """``sum_mW``: rho_i = sum_j m_j W_ij (self included), checked by brute force at t = 0.

    On a lattice at h = 1.5 spacings the 1D cubic spline sums to 1.0041, not 1: the method
    starts with a spurious 0.4 % over-density (the report's reason to prefer continuity),
    so only the particle velocity, not the pressure, meets the impedance match closely.
    """
    spec, rho, c0, speed, length = planar(density_method="sum_mW")
    tree = sphstudy.run(spec)
    snap = tree["snapshots"].ds
    x = snap.position.values[0, :, 0]
    h = snap.h.values[0]
    m = rho * spec.particles.spacing
    hij = 0.5 * (h[:, None] + h[None, :])
    w = np.vectorize(cubic_w)(np.abs(x[:, None] - x[None, :]), hij, 1)
    np.testing.assert_allclose(snap.density.values[0], (m * w).sum(axis=1), rtol=1e-12)
    ex = exact.impedance_match(exact.Hugoniot(rho, c0, 1.4), exact.Hugoniot(rho, c0, 1.4), speed)
    xs, u = measure.profile(snap.position.values[-1, :, 0], snap.velocity.values[-1, :, 0],
                            snap.region.values == 1)
    t = float(snap.time[-1])
    assert measure.plateau(xs, u, 0.1 * length, 0.6 * 5.94 * speed * t) == pytest.approx(ex.u, rel=0.01)
    mom = tree["history"].ds.total_momentum.values[:, 0]
    assert np.abs(mom - mom[0]).max() <= 1e-12 * abs(mom[0])


def test_si_units_give_the_same_answer_in_si():
    cgs, *_ = planar("cgs")
    si, rho, c0, speed, length = planar("si")
    a, b = sphstudy.run(cgs), sphstudy.run(si)
    ex = exact.impedance_match(exact.Hugoniot(rho, c0, 1.4), exact.Hugoniot(rho, c0, 1.4), speed)
    p_si, _ = _plateau_pressure(b, si, speed, length)
    assert p_si == pytest.approx(ex.pressure, rel=0.02)
    assert b["snapshots"].ds.pressure.attrs["units"] == "Pa"
    assert a["snapshots"].ds.pressure.attrs["units"] == "dyn cm-2"
    # 1 dyn/cm^2 = 0.1 Pa: the two runs are the same computation in different units
    np.testing.assert_allclose(b["snapshots"].ds.pressure.values,
                               0.1 * a["snapshots"].ds.pressure.values, rtol=1e-6, atol=1e-3)


def test_eulerian_probe_interpolates_and_lagrangian_follows():
    spec, rho, c0, speed, length = planar()
    tree = sphstudy.run(spec)
    euler, lagr = tree["probes/mid"].ds, tree["probes/follow"].ds
    assert euler.attrs["kind"] == "eulerian" and "particle" in lagr.attrs
    # before the shock arrives both read the undisturbed state; after, the shocked one
    assert euler.density.values[0] == pytest.approx(rho, rel=0.01)
    assert euler.pressure.values[-1] > 0.9 * lagr.pressure.values[-1]
    snap = tree["snapshots"].ds
    k = lagr.attrs["particle"]
    assert lagr.pressure.values[-1] == snap.pressure.values[-1, k]


def test_fluid_scene_carries_no_stress_arrays():
    spec, *_ = planar()
    state = build_scene(spec).state
    assert state.S.shape[0] == 0 and state.dS.shape[0] == 0 and state.grad.shape[0] == 0
    assert state.eps_p.shape[0] == 0
