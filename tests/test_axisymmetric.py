"""Axisymmetric (r-z) runs (solver/axisymmetry.py; docs/choices.md, "Axisymmetric
runs"): ring masses, equilibrium of a uniform stress next to the axis, the mirror
images, and conservation with every pair option. The impact along the axis against the exact
answer is in test_planar.py, the deck import in test_sphinx.py.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import j0, j1

import sphstudy
from solver import axisymmetry
from solver.coupling import NORMAL_STRESS, PairCoupling
from solver.kernels import CUBIC_SPLINE, WENDLAND_C4, kernel_w
from solver.materials import material_row
from solver.simulation import Numerics, Simulation, State
from sphstudy.runner.scene import build_scene
from sphstudy.verify.taylor import bar_shape
from tiny_specs import merge, tiny_spec

RHO0, C0 = 2.703, 5.24e5  # aluminium, CGS
G, Y = 2.65e11, 2.75e9
STUDIES = Path(__file__).resolve().parents[1] / "studies"


def _cylinders(**update):
    """A disc (radius 0.4, thickness 0.3) on a cylinder (length 0.5), about the y axis."""
    data = tiny_spec(geometry="axisymmetric", regions={
        "flyer": {"shape": {"lower": [0.0, 0.5], "upper": [0.4, 0.8]}, "velocity": [0.0, -2.0e4]},
        "target": {"shape": {"lower": [0.0, 0.0], "upper": [0.4, 0.5]}}})
    return sphstudy.parse_spec(merge(data, update))


def test_particles_are_rings_of_the_lattice_at_positive_radius():
    """Masses 2 pi r rho spacing^2: the lattice's midpoint rule integrates r exactly, so a
    cylinder's mass is pi R^2 L rho to round-off; no particle sits on or past the axis;
    ``nparticles`` counts the particles of the r >= 0 half."""
    scene = build_scene(_cylinders())
    s = scene.state
    assert s.x[:, 0].min() == pytest.approx(0.5 * scene.spacing)
    for k, length in enumerate([0.3, 0.5]):
        assert s.m[s.mat == k].sum() == pytest.approx(np.pi * 0.4**2 * length * 2.7, rel=1e-12)
    counted = build_scene(_cylinders(particles={"spacing": None, "nparticles": 128}))
    assert counted.spacing == pytest.approx(0.05) and len(counted.state.m) == 128


def test_a_uniform_stress_is_in_equilibrium_up_to_the_axis():
    """A cylinder at rest, compressed and carrying a uniform deviator with S_tt = S_rr:
    away from its free surfaces every particle, those next to the axis included, has
    no acceleration (to 1e-12 of P / (rho spacing)). With the exact 1/r in the hoop
    force the first column would be pushed outward at about P / (rho r)."""
    spec = _cylinders(regions={"flyer": {"density": 2.75, "velocity": [0.0, 0.0]},
                               "target": {"density": 2.75}})
    scene = build_scene(spec)
    s = scene.state
    a = Y / 6.0  # S = diag(a, -2a), S_tt = a: sqrt(3 J2) = 3a = Y/2
    s.S[:, 0, 0], s.S[:, 1, 1] = a, -2.0 * a
    sim = Simulation(s, scene.table, scene.numerics, scene.coupling)
    sim.evaluate()
    reach = 2.0 * s.h.max()
    inside = (s.x[:, 0] < 0.4 - reach) & (s.x[:, 1] > reach) & (s.x[:, 1] < 0.8 - reach)
    assert (s.x[inside, 0] < scene.spacing).sum() >= 4  # the column next to the axis
    scale = s.p.max() / (s.rho.max() * scene.spacing)
    assert s.p.min() > 1e9 and np.abs(s.dv[inside]).max() <= 1e-12 * scale


def test_a_cylinder_breathes_at_its_exact_radial_frequency():
    """A long elastic cylinder (radius 20 spacings) started in its fundamental radial
    mode, v_r = V J1(k r) with (lambda + 2G) kR J0(kR) = 2G J1(kR) (the plane-strain
    breathing of a free solid cylinder), at rest in stress: on the part its ends have
    not yet reached, the mode's amplitude must follow V cos(omega t). It crosses zero
    at T/4 to 2 % and reaches -V at T/2 to 3 %; the hoop force, the hoop strain and the
    free surface are all in that frequency. (Measured: T/4 late by 2.7 %, 0.65 % and
    -0.10 % at 10, 20 and 40 spacings; the formulation of the previous release, whose
    hoop force also cancelled half the free surface's traction, was 25 % late.)"""
    radius, half = 0.4, 0.8
    spec = sphstudy.parse_spec(tiny_spec(
        geometry="axisymmetric", particles={"spacing": 0.02},
        regions={"flyer": {"shape": {"lower": [0.0, -half], "upper": [radius, 0.0]},
                           "velocity": [0.0, 0.0]},
                 "target": {"shape": {"lower": [0.0, 0.0], "upper": [radius, half]}}}))
    scene = build_scene(spec)
    s = scene.state
    rho = spec.regions["target"].density
    lam = rho * spec.materials.eos["al"].c0 ** 2 - 2.0 * G / 3.0
    kr = brentq(lambda q: (lam + 2.0 * G) * q * j0(q) - 2.0 * G * j1(q), 1.0, 3.0)
    k = kr / radius
    period = 2.0 * np.pi / (k * np.sqrt((lam + 2.0 * G) / rho))
    s.v[:, 0] = 1.0e2 * j1(k * s.x[:, 0])  # 1 m/s: elastic, linear
    sim = Simulation(s, scene.table, scene.numerics, scene.coupling)
    sim.initialise()
    mid = np.abs(s.x[:, 1]) < 0.15  # the ends' release reaches it after 1.0 us = 0.56 T
    shape = s.m[mid] * j1(k * s.x[mid, 0])

    def amplitude():
        return (shape * s.v[mid, 0]).sum() / (shape * j1(k * s.x[mid, 0])).sum()

    v0 = amplitude()
    t, a = [0.0], [1.0]
    while s.t < 0.52 * period:
        sim.step()
        assert sim.status is None, sim.status
        t.append(s.t)
        a.append(amplitude() / v0)
    t, a = np.array(t), np.array(a)
    i = np.nonzero(a < 0.0)[0][0]
    zero = t[i - 1] + (t[i] - t[i - 1]) * a[i - 1] / (a[i - 1] - a[i])
    assert zero == pytest.approx(0.25 * period, rel=0.02)
    assert a.min() == pytest.approx(-1.0, abs=0.03)


def test_mirror_images_and_reflection_turn_the_radial_parts():
    x = np.array([[0.05, 1.0], [0.5, 2.0], [0.01, 3.0]])
    h = np.full(3, 0.1)
    mirror = axisymmetry.Mirror(x, h)  # within two supports (0.4) of the axis
    assert mirror.source.tolist() == [0, 2]
    np.testing.assert_array_equal(mirror.extend(x, axisymmetry.VECTOR)[3:],
                                  [[-0.05, 1.0], [-0.01, 3.0]])
    t = np.arange(12.0).reshape(3, 2, 2)
    image = mirror.extend(t, axisymmetry.TENSOR)[3:]
    np.testing.assert_array_equal(image[:, 0, 1], -t[[0, 2], 0, 1])
    np.testing.assert_array_equal(image[:, 1, 1], t[[0, 2], 1, 1])
    assert mirror.extend(np.zeros((0, 2, 2)), axisymmetry.TENSOR).shape == (0, 2, 2)
    # a ring through the axis: r -> -r, v_r -> -v_r, S_rz -> -S_rz for it alone
    x[1, 0] = -0.2
    v = np.ones((3, 2))
    S = np.ones((3, 2, 2))
    assert axisymmetry.reflect(x, (v,), (S,)) == 1
    assert x[1, 0] == 0.2 and v[:, 0].tolist() == [1.0, -1.0, 1.0]
    assert S[1].tolist() == [[1.0, -1.0], [-1.0, 1.0]] and S[0].tolist() == [[1.0, 1.0], [1.0, 1.0]]


@pytest.mark.parametrize("kernel, factor, sum_density, corrected", [
    (CUBIC_SPLINE, 0.5, False, False), (WENDLAND_C4, -1.0, False, True),
    (CUBIC_SPLINE, 2.0, True, False)])
def test_two_colliding_rings_conserve_with_every_option(kernel, factor, sum_density, corrected):
    """Two jittered blocks of rings in two groups, one converging on the axis and moving
    along it onto the other, with strength, artificial stress, variable h, a disconnect
    factor and pmin failure cutting damaged pairs (as in the 3D test): the axial
    momentum to 1e-12 of the largest |p| and the energy to 1e-3 (the radial momentum of
    rings is no conserved quantity). Mass is the rings' and never changes."""
    rng = np.random.default_rng(11)
    dx = 0.1
    k = np.meshgrid(np.arange(8), np.arange(6), indexing="ij")
    block = np.column_stack([(a.ravel() + 0.5) * dx for a in k])
    x = np.vstack([block, block + np.array([0.0, 0.6])])
    x += 0.1 * dx * rng.uniform(-1.0, 1.0, x.shape)
    n = len(x)
    group = np.repeat([0, 1], n // 2)
    v = np.zeros((n, 2))
    v[group == 1] = [-1.5e4, -8.0e4]
    table = np.vstack([material_row(rho0=RHO0, c0=C0, s=1.4, gamma0=1.97, gamma1=0.0,
                                    pmin=-5.0e9, shear_modulus=G, yield_stress=Y)] * 2)
    m = 2.0 * np.pi * x[:, 0] * RHO0 * dx**2
    state = State.create(x, v, np.full(n, RHO0), np.zeros(n), m, group, h=np.full(n, 1.5 * dx),
                         strength=True, keep_grad=False, track_plastic=True, group=group,
                         ngroups=2, failure=not sum_density)
    coupling = PairCoupling(np.array([[1.0, 1.0 - factor], [1.0 - factor, 1.0]]), True,
                            NORMAL_STRESS, not sum_density, True)
    numerics = Numerics(dim=2, spacing=dx, kernel=kernel, sum_density=sum_density,
                        stress_epsilon=0.3, gradient_correction=corrected, axisymmetric=True)
    sim = Simulation(state, table, numerics, coupling)
    sim.initialise()
    s = sim.state

    def totals():
        return (s.m * s.v[:, 1]).sum(), (s.m * (0.5 * (s.v * s.v).sum(axis=1) + s.e)).sum()

    p0, e0 = totals()
    scale = np.abs(s.m * s.v[:, 1]).max() * n
    for _ in range(60):
        sim.step()
        assert sim.status is None, sim.status
    p1, e1 = totals()
    assert abs(p1 - p0) <= 1e-12 * scale
    assert abs(e1 - e0) <= 1e-3 * e0
    assert np.array_equal(s.m, m) and s.x[:, 0].min() >= 0.0
    assert np.abs(s.S).max() > 0.1 * Y  # the blocks did load each other
    assert np.all(np.isfinite(s.S)) and np.array_equal(s.S, np.swapaxes(s.S, 1, 2))


def test_an_eulerian_probe_on_the_axis_sees_both_halves_of_its_kernel():
    """A probe on the axis of a cylinder at rest in a uniform state: the particles and
    their mirror images are the plane-strain strip |x| <= 0.4 on the same lattice, each
    of area spacing^2, so the probe reads what it reads in that strip (not half of it),
    and the rz shear, odd in r, cancels exactly."""
    update = dict(regions={"flyer": {"density": 2.75, "velocity": [0.0, 0.0]},
                           "target": {"density": 2.75}},
                  output={"probes": [{"name": "axis", "kind": "eulerian", "position": [0.0, 0.4],
                                      "variables": ["pressure", "stressd"]}]},
                  control={"max_steps": 2})
    tree = sphstudy.run(_cylinders(**update))
    strip = merge(_cylinders(**update).model_dump(by_alias=True, exclude_none=True),
                  {"geometry": "cartesian", "regions": {
                      "flyer": {"shape": {"lower": [-0.4, 0.5]}},
                      "target": {"shape": {"lower": [-0.4, 0.0]}}}})
    plane = sphstudy.run(sphstudy.parse_spec(strip))
    probe, reference = (t["probes"]["axis"].to_dataset() for t in (tree, plane))
    assert tree.attrs["geometry"] == "axisymmetric" and probe.neighbours.values[0] > 0
    assert probe.pressure.values[0] == pytest.approx(reference.pressure.values[0], rel=1e-12)
    labels = [str(c) for c in probe.component.values]
    assert probe.stressd.values[:, labels.index("xy")].tolist() == [0.0] * len(probe.time)


def test_a_ring_alone_thins_as_it_expands():
    """A ring with no neighbour (a particle flung off a surface) has no pair sums to
    measure 1/r with: it takes its own, so that its density follows rho r = const as its
    radius grows, its area m / eta and so its h stay fixed, and the hoop tension (the
    pressure's and the deviator's) slows it with the energy conserved. (With the pair
    sums' 1/r, zero here, rho and the pressure stayed frozen and h shrank as r^-1/2: the
    time step collapsed.) No ring is near the axis, so the pair pass has no mirror
    image, which an r-z run must allow."""
    r0, v0, dx = 0.5, 1.0e4, 0.01
    table = material_row(rho0=RHO0, c0=C0, s=1.4, gamma0=1.97, gamma1=0.0,
                         pmin=-1.0e12, shear_modulus=G, yield_stress=Y)[None]
    state = State.create(np.array([[r0, 0.0]]), np.array([[v0, 0.0]]), [RHO0], [0.0],
                         [2.0 * np.pi * r0 * RHO0 * dx**2], [0], h=[1.5 * dx],
                         strength=True, keep_grad=False, track_plastic=False)
    sim = Simulation(state, table, Numerics(dim=2, spacing=dx, axisymmetric=True))
    sim.initialise()
    s = sim.state
    h0, e0 = s.h[0], s.m[0] * 0.5 * v0**2
    for _ in range(100):
        sim.step()
        assert sim.status is None, sim.status
    r = s.x[0, 0]
    assert s.nn[0] == 0 and r > r0 + 0.5 * v0 * s.t
    assert s.rho[0] * r == pytest.approx(RHO0 * r0, rel=1e-6)
    assert s.h[0] == pytest.approx(h0, rel=1e-6)
    assert s.p[0] < 0.0 and s.v[0, 0] < v0
    assert s.S[0, 0, 0] < 0.0 < -(s.S[0, 0, 0] + s.S[0, 1, 1])  # stretched in the hoop
    assert s.m[0] * (0.5 * s.v[0, 0]**2 + s.e[0]) == pytest.approx(e0, rel=1e-6)


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C4])
def test_the_pair_radius_makes_axial_derivatives_exact_next_to_the_axis(kernel):
    """The pair radius s(r) = r + h phi(r/h) solves (s(r) + <s(|r'|)>) / 2 = r, the mean
    taken with the kernel's marginal along r over both sides of the axis: then the pair
    sums' weights k = (s_i + s_j) / (2 r_i) average to 1 in the axial direction at every
    r. Checked with an independent quadrature of the kernel; far from the axis s = r."""
    from scipy.integrate import quad

    phi = axisymmetry.pair_radius_table(kernel)
    step = axisymmetry.PAIR_RADIUS_STEP

    def s(r):
        return r + np.interp(r, np.arange(len(phi)) * step, phi, right=0.0)

    def marginal(u):
        top = np.sqrt(4.0 - u * u)
        return 2.0 * quad(lambda t: kernel_w(kernel, np.hypot(u, t), 1.0, 2), 0.0, top)[0]

    du = np.linspace(-2.0, 2.0, 801)
    weight = np.array([marginal(abs(u)) for u in du])  # M(r - r') at r - r' = du
    for r in (0.05, 0.2, 1.0 / 3.0, 0.5, 1.0, 1.7):
        mean = np.trapezoid(s(np.abs(r - du)) * weight, du)
        assert 0.5 * (s(r) + mean) == pytest.approx(r, abs=2e-4)
    assert phi[0] < -0.2  # next to the axis the pair radius is well below r
    assert np.abs(phi[int(3.0 / step):]).max() < 1e-3


def test_the_taylor_bar_measures_see_rings_and_a_3d_lattice_alike():
    """``bar_shape`` on undeformed bars of radius R = 8 spacings: the rings' contact face
    is R to the midpoint rule's 0.4 %, the 3D lattice's to 2 % (a lattice cut to a
    circle); a foot spread to twice the radius doubles both measures; the length is the
    top plus half a spacing."""
    d, R = 0.04, 0.32
    r, y = np.meshgrid((np.arange(8) + 0.5) * d, (np.arange(81) + 0.5) * d)
    rings = np.column_stack([r.ravel(), y.ravel()])
    g = (np.arange(-8, 8) + 0.5) * d
    cube = np.stack(np.meshgrid(g, (np.arange(81) + 0.5) * d, g), -1).reshape(-1, 3)
    cube = cube[np.hypot(cube[:, 0], cube[:, 2]) <= R]
    for x, m, rel in ((rings, rings[:, 0], 0.004), (cube, np.ones(len(cube)), 0.02)):
        shape = bar_shape(x, m, d)
        assert shape["length"] == pytest.approx(3.24, rel=1e-12)
        assert shape["foot_face"] == pytest.approx(R, rel=rel)
        wide = x.copy()
        wide[:, [0] if x.shape[1] == 2 else [0, 2]] *= 2.0
        assert bar_shape(wide, m, d)["foot_face"] == pytest.approx(2.0 * shape["foot_face"])
    assert bar_shape(rings, rings[:, 0], d)["foot_extent"] == pytest.approx(R)
    with pytest.raises(ValueError, match="above the wall"):
        bar_shape(-rings, rings[:, 0], d)


@pytest.fixture(scope="module")
def taylor_bars():
    """The Taylor bar of studies/ run axisymmetric and in 3D at 8 particles per radius
    (half a minute and about seven minutes on 2 cores): ``bar_shape`` of each at 100 us."""
    shapes = {}
    for name in ("taylor_bar_rz.yaml", "taylor_bar_3d.yaml"):
        spec = sphstudy.load_spec(STUDIES / name)
        spec = sphstudy.parse_spec({**spec.model_dump(by_alias=True), "output": {
            "snapshots": {"interval": spec.control.max_time, "variables": ["pressure"]}}})
        tree = sphstudy.run(spec)
        assert tree.attrs["classification"] == "stable", tree.attrs["reason"]
        x = np.asarray(tree["snapshots"]["position"].values[-1], dtype=float)
        shapes[spec.geometry] = bar_shape(x, build_scene(spec).state.m, spec.particles.spacing)
    return shapes["axisymmetric"], shapes["cartesian"]


@pytest.mark.long
def test_a_taylor_bar_keeps_its_3d_length_and_contact_face(taylor_bars):
    """The axisymmetric Taylor bar against the same bar in 3D: final length and the foot's
    contact face (``foot_face``) within 3 %. (Measured: +2.3 % and +0.8 %. At 12 per
    radius, not run here, the 3D foot is 6 % wider and the face agrees to -4.5 % only:
    docs/choices.md, "Axisymmetric runs".)"""
    rz, solid = taylor_bars
    assert rz["length"] == pytest.approx(solid["length"], rel=0.03)
    assert rz["foot_face"] == pytest.approx(solid["foot_face"], rel=0.03)


@pytest.mark.long
@pytest.mark.xfail(strict=True, reason="the outer two ring columns spread along the wall as "
                   "a skirt: the foot's outline is 5 % wider than in 3D (docs/choices.md)")
def test_a_taylor_bar_keeps_its_3d_foot_outline(taylor_bars):
    """The outermost particle's radius (``foot_extent``) within 3 % of the 3D run's."""
    rz, solid = taylor_bars
    assert rz["foot_extent"] == pytest.approx(solid["foot_extent"], rel=0.03)
