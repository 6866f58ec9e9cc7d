"""Planar impact against the exact impedance match and HEL (docs/model.md section 10).

The specs are the ones shipped in ``studies/``; the exact answers are computed here from
the spec's own material parameters with ``sphstudy.verify.exact``.
"""

from pathlib import Path

import numpy as np
import pytest

import sphstudy
import profiles as measure
from sphstudy.verify import exact

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def _hugoniot(spec, region):
    eos = spec.materials.eos[spec.regions[region].eos]
    return exact.Hugoniot(eos.solid_density, eos.c0, eos.s)


def _elastic(spec):
    r = spec.regions["target"]
    eos, st = spec.materials.eos[r.eos], spec.materials.strength[r.strength]
    return (exact.longitudinal_speed(eos.solid_density, eos.c0, st.shear_modulus),
            exact.hugoniot_elastic_limit(eos.solid_density, eos.c0, st.shear_modulus, st.yield_),
            st.yield_)


def _target_profiles(snap, k, dim, spacing):
    """x-sorted profiles of the target along its centre line (one lattice row in 2D and
    3D, that of the first lattice points above the centre)."""
    pos = snap.position.values[k]
    select = snap.region.values == 1
    for axis in range(1, dim):
        select &= (pos[:, axis] > 0) & (pos[:, axis] < spacing)
    fields = {name: snap[name].values[k] for name in snap.data_vars
              if snap[name].dims[:2] == ("time", "particle")}
    fields["u"] = snap.velocity.values[k][:, 0]
    if "stressd" in fields:
        fields["sigma"] = fields["pressure"] - fields["stressd"][:, 0]  # -sigma_xx
        fields["sxx"] = fields["stressd"][:, 0]
    out = {}
    for name, values in fields.items():
        if values.ndim == 1:
            x, out[name] = measure.profile(pos[:, 0], values, select)
    return x, out


@pytest.fixture(scope="module")
def results():
    cache = {}

    def get(name):
        if name not in cache:
            spec = sphstudy.load_spec(STUDIES / name)
            cache[name] = (spec, sphstudy.run(spec))
        return cache[name]

    return get


@pytest.mark.parametrize("name", ["planar_al_al.yaml", "planar_al_fe.yaml"])
def test_hydro_impact_matches_impedance_match(results, name):
    spec, tree = results(name)
    flyer = spec.regions["flyer"]
    ex = exact.impedance_match(_hugoniot(spec, "flyer"), _hugoniot(spec, "target"),
                               flyer.velocity[0])
    snap = tree["snapshots"].ds
    times, fronts = [], []
    for k in range(1, snap.sizes["time"]):
        t = float(snap.time[k])
        x, f = _target_profiles(snap, k, 1, None)
        fronts.append(measure.leading_front(x, f["pressure"], 0.5 * ex.pressure))
        times.append(t)
    # the shocked target between the interface (u t) and the shock (Us t), at the end
    xi, xs = ex.u * t, ex.shock_speed_target * t
    lo, hi = xi + 0.25 * (xs - xi), xi + 0.75 * (xs - xi)
    assert measure.plateau(x, f["pressure"], lo, hi) == pytest.approx(ex.pressure, rel=0.02)
    assert measure.plateau(x, f["u"], lo, hi) == pytest.approx(ex.u, rel=0.01)
    assert measure.front_speed(times, fronts) == pytest.approx(ex.shock_speed_target, rel=0.02)


@pytest.mark.slow
def test_elastic_precursor_and_hel_1d(results):
    spec, tree = results("planar_al_al_strength.yaml")
    c_l, hel, y = _elastic(spec)
    snap = tree["snapshots"].ds
    times, fronts = [], []
    for k in range(1, snap.sizes["time"]):
        x, f = _target_profiles(snap, k, 1, None)
        fronts.append(measure.leading_front(x, f["sigma"], 0.5 * hel))
        times.append(float(snap.time[k]))
    assert measure.front_speed(times, fronts) == pytest.approx(c_l, rel=0.03)
    # the precursor plateau: between the plastic shock and the elastic front
    plastic = measure.leading_front(x, f["sigma"], 3.0 * hel)
    elastic = fronts[-1]
    gap = elastic - plastic
    assert gap > 0.1, "the elastic precursor must have separated from the plastic shock"
    lo, hi = plastic + 0.3 * gap, elastic - 0.3 * gap
    assert measure.plateau(x, f["sigma"], lo, hi) == pytest.approx(hel, rel=0.03)
    seq = np.sqrt(3.0) * f["sqrt_J2"]
    assert measure.yield_onset_stress(x, f["sigma"], seq, y) == pytest.approx(hel, rel=0.03)
    # behind the plastic shock the deviator sits on the yield surface: |S_xx| = 2Y/3
    behind = (x > 0.2 * plastic) & (x < 0.8 * plastic)
    assert np.median(np.abs(f["sxx"][behind])) == pytest.approx(2.0 * y / 3.0, rel=0.02)


def _ahead_of_yield(spec, tree, dim):
    """On the target's centre-line row at the end: the HEL of yield onset (with the exact
    one and Y), and the deviator components (``stressd`` as labelled) of the loaded
    particles ahead of yield, in x order."""
    _, hel, y = _elastic(spec)
    snap = tree["snapshots"].ds
    spacing = spec.particles.spacing
    x, f = _target_profiles(snap, -1, dim, spacing)
    seq = np.sqrt(3.0) * f["sqrt_J2"]
    onset = measure.yield_onset_stress(x, f["sigma"], seq, y)
    ahead = np.arange(len(x)) > np.nonzero(seq >= y * (1.0 - 1e-9))[0][-1]
    loaded = ahead & (seq > 0.05 * y)
    pos = snap.position.values[-1]
    row = (snap.region.values == 1) & np.all((pos[:, 1:] > 0) & (pos[:, 1:] < spacing), axis=1)
    stressd = snap.stressd.values[-1][row][np.argsort(pos[row, 0])][loaded]
    labels = [str(c) for c in snap.component.values]
    return onset, hel, {label: stressd[:, k] for k, label in enumerate(labels)}


def test_plane_strain_strip_gives_the_1d_hel(results):
    spec, tree = results("planar_al_al_strip.yaml")
    onset, hel, sd = _ahead_of_yield(spec, tree, 2)
    assert onset == pytest.approx(hel, rel=0.03)
    # uniaxial strain on the centre line ahead of yield: S_yy = S_zz = -S_xx / 2
    assert len(sd["xx"]) >= 5
    np.testing.assert_allclose(sd["yy"], -0.5 * sd["xx"], rtol=1e-3)
    np.testing.assert_allclose(sd["zz"], -0.5 * sd["xx"], rtol=1e-3)


@pytest.mark.parametrize("name", ["planar_al_al_strength_3d.yaml", "planar_al_fe_strength_3d.yaml"])
def test_3d_slab_gives_the_uniaxial_strain_answer(results, name):
    """A slab 32 spacings wide: on the centre line the 3D deviator (all six components, no
    plane-strain assumption) must give the 1D answer until the side release arrives:
    the shocked state within 2 % of the exact one, the HEL of yield onset within 3 %,
    and ahead of yield S_yy = S_zz = -S_xx / 2 with next to no shear."""
    spec, tree = results(name)
    assert tree.attrs["error_plateau"] <= 0.02
    onset, hel, sd = _ahead_of_yield(spec, tree, 3)
    assert onset == pytest.approx(hel, rel=0.03)
    assert len(sd["xx"]) >= 2
    np.testing.assert_allclose(sd["yy"], -0.5 * sd["xx"], rtol=1e-3)
    np.testing.assert_allclose(sd["zz"], -0.5 * sd["xx"], rtol=1e-3)
    # the row is half a spacing off the centre line: a little shear, no more
    shear = np.abs(np.stack([sd["xy"], sd["yz"], sd["xz"]])).max()
    assert shear <= 1e-2 * np.abs(sd["xx"]).max()


@pytest.mark.parametrize("name", ["planar_al_al_strength_rz.yaml", "planar_al_fe_strength_rz.yaml"])
def test_impact_along_the_axis_of_a_cylinder_gives_the_uniaxial_strain_answer(results, name):
    """The slab's impact along the axis of an axisymmetric cylinder (64 spacings in
    radius): on the column next to the axis (r = spacing/2) the shocked state within 2 %
    of the exact one and the HEL of yield onset within 3 %; ahead of yield the hoop and
    radial deviators are -S_yy/2 (the column is half a spacing off the axis: to 2 %,
    with a little shear; measured 1.6 %)."""
    spec, tree = results(name)
    assert tree.attrs["error_plateau"] <= 0.02
    _, hel, y = _elastic(spec)
    snap = tree["snapshots"].ds
    pos, sd = snap.position.values[-1], snap.stressd.values[-1]
    column = (snap.region.values == 1) & (pos[:, 0] < spec.particles.spacing)
    order = np.argsort(pos[column, 1])
    axial, sd = pos[column, 1][order], sd[column][order]
    sigma = snap.pressure.values[-1][column][order] - sd[:, 1]  # -sigma_yy
    seq = np.sqrt(3.0) * snap.sqrt_J2.values[-1][column][order]
    assert measure.yield_onset_stress(axial, sigma, seq, y) == pytest.approx(hel, rel=0.03)
    ahead = np.arange(len(seq)) > np.nonzero(seq >= y * (1.0 - 1e-9))[0][-1]
    loaded = ahead & (seq > 0.05 * y)
    assert loaded.sum() >= 5
    labels = [str(c) for c in snap.component.values]
    assert labels == ["xx", "yy", "zz", "xy"]  # r, axial, hoop, r-axial
    rr, yy, tt, ry = (sd[loaded, k] for k in range(4))
    np.testing.assert_allclose(rr, -0.5 * yy, rtol=2e-2)
    np.testing.assert_allclose(tt, -0.5 * yy, rtol=2e-2)
    assert np.abs(ry).max() <= 3e-2 * np.abs(yy).max()
