"""Weld layers (docs/model.md section 8): the particles a layer takes, the specs refused,
and a weld that spalls at its own pmin where two release waves meet."""

from __future__ import annotations

import copy
from math import ceil, floor

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sphstudy
from solver import linear_us_up
from solver.materials import C0, PMIN, RHO0, S
from sphstudy.runner import run
from sphstudy.runner.scene import build_scene, material_table_row
from sphstudy.spec import SpecError
from tiny_specs import AL_EOS, CU_EOS, put, tiny_1d_spec, tiny_spec

WELD_EOS = dict(CU_EOS, pmin=-1.0e9)


def _with_layer(data, rows, **region):
    """``data`` with a weld layer of ``rows`` rows between its flyer and target."""
    data = copy.deepcopy(data)
    data["materials"]["eos"]["weld"] = dict(WELD_EOS)
    data["regions"]["weld"] = {"shape": {"type": "layer", "between": ["flyer", "target"],
                                         "rows": rows}, "eos": "weld", **region}
    return data


def _one_d():
    """The 1D rods meeting at x = 0, in two groups, the spacing set by a particle count (the
    layer must not change it)."""
    data = tiny_1d_spec(groups={"a": ["flyer"], "b": ["target"]})
    data["regions"]["target"]["density"] = 9000.0
    return put(data, "particles", {"nparticles": 150})


def _two_d():
    """A box on a box: the flyer below y = 0, the target above, 10 particles a row."""
    data = tiny_spec()
    put(data, "regions.flyer.shape", {"type": "box", "lower": [0.0, -0.25], "upper": [0.5, 0.0]})
    put(data, "regions.target.shape", {"type": "box", "lower": [0.0, 0.0], "upper": [0.5, 0.25]})
    put(data, "regions.target.density", 2.8)
    return data


# --- the particles a layer takes ---------------------------------------------


@pytest.mark.parametrize("rows", [1, 2, 3])
@pytest.mark.parametrize("base, axis", [(_one_d, 0), (_two_d, 1)], ids=["1d", "2d"])
def test_layer_takes_rows_from_both_sides_and_keeps_every_particle(base, axis, rows):
    data = base()
    weld_v = [3.0, 0.0][: data["dimension"]]
    plain = build_scene(sphstudy.parse_spec(data))
    scene = build_scene(sphstudy.parse_spec(_with_layer(
        data, rows, density=9500.0, velocity=weld_v, energy=7.0)))
    s, p = scene.state, plain.state
    assert scene.spacing == plain.spacing
    np.testing.assert_array_equal(s.x, p.x)  # the same lattice points, in the same order
    weld = scene.region_names.index("weld")
    layer = s.mat == weld
    spacing = scene.spacing
    mass_change = 0.0
    for name, expected in (("flyer", ceil(rows / 2)), ("target", floor(rows / 2))):
        source = plain.region_names.index(name)
        taken = layer & (p.mat == source)
        # lattice row k of a region lies (k + 1/2) spacings from the interface at 0
        k = np.floor(np.abs(p.x[:, axis]) / spacing + 1e-9).astype(int)
        row_length = np.count_nonzero((p.mat == source) & (k == 0))
        assert sorted(set(k[taken])) == list(range(expected))
        assert np.count_nonzero(taken) == expected * row_length
        assert np.all(s.mat[(p.mat == source) & ~layer] == source)
        mass_change += (9500.0 - data["regions"][name]["density"]) * expected * row_length
    assert np.all(layer == (p.mat != s.mat))
    np.testing.assert_array_equal(s.group, p.group)  # each particle keeps its region's group
    np.testing.assert_array_equal(scene.group, s.group)  # what the snapshots write
    assert set(s.group[layer]) == ({0} if rows == 1 else {0, 1})
    assert s.m.sum() - p.m.sum() == pytest.approx(mass_change * spacing**s.x.shape[1], rel=1e-9)
    assert np.all(s.rho[layer] == 9500.0) and np.all(s.e[layer] == 7.0)
    np.testing.assert_array_equal(s.v[layer], np.broadcast_to(weld_v, s.v[layer].shape))
    assert scene.table[weld, PMIN] == WELD_EOS["pmin"]


# --- specs refused ---------------------------------------------------------------


def _refused(data, build=False):
    """Path -> reason of every problem ``data`` has (found building the scene if ``build``)."""
    with pytest.raises(SpecError) as info:
        spec = sphstudy.parse_spec(data)
        if build:
            build_scene(spec)
    return dict(info.value.problems)


def _second_layer(data, between):
    data["regions"]["seam"] = {"shape": {"type": "layer", "between": between, "rows": 1},
                               "eos": "weld", "density": 9000.0}
    return data


REFUSED = [
    ("unknown region", lambda d: put(d, "regions.weld.shape.between.1", "nose"),
     "regions.weld.shape.between.1", "unknown region 'nose' (known: 'flyer', 'target', 'weld')"),
    ("the layer itself", lambda d: put(d, "regions.weld.shape.between.0", "weld"),
     "regions.weld.shape.between.0", "a layer cannot lie between itself"),
    ("one region twice", lambda d: put(d, "regions.weld.shape.between.1", "flyer"),
     "regions.weld.shape.between", "the two regions must differ (got 'flyer' twice)"),
    ("between a layer", lambda d: _second_layer(d, ["weld", "target"]),
     "regions.seam.shape.between.0", "region 'weld' is a layer itself"),
    ("two layers on one pair", lambda d: _second_layer(d, ["target", "flyer"]),
     "regions.seam.shape.between", "already have a layer between them (regions.weld)"),
    ("transforms", lambda d: put(d, "regions.weld.transforms", [{"translate": [1.0e-3]}]),
     "regions.weld.transforms", "takes no transforms"),
    ("in a group", lambda d: put(d, "groups.a", ["flyer", "weld"]),
     "groups.a.1", "region 'weld' is a layer: its particles keep the groups"),
]


@pytest.mark.parametrize("mutate, path, reason", [c[1:] for c in REFUSED],
                         ids=[c[0] for c in REFUSED])
def test_bad_layers_are_refused_at_their_field(mutate, path, reason):
    problems = _refused(mutate(_with_layer(_one_d(), 2, density=9000.0)))
    assert reason in problems[path], problems


def test_a_layer_between_regions_that_do_not_touch_is_refused():
    data = put(_with_layer(_one_d(), 2, density=9000.0), "regions.target.shape.lower", [1.0e-3])
    problems = _refused(data, build=True)
    assert "regions 'flyer' and 'target' do not touch" in problems["regions.weld.shape.between"]


def test_a_layer_may_not_take_a_whole_region_or_another_layers_points():
    data = _with_layer(_one_d(), 2, density=9000.0)
    put(data, "regions.mid", {"shape": {"type": "box", "lower": [0.0], "upper": [1.0e-4]},
                              "density": 9000.0, "eos": "cu"})
    put(data, "regions.target.shape.lower", [1.0e-4])
    put(data, "regions.weld.shape.between", ["flyer", "mid"])
    problems = _refused(_second_layer(data, ["mid", "target"]), build=True)
    assert "overlaps layer 'weld'" in problems["regions.seam"]
    assert "gives every particle to a layer" in problems["regions.mid"]


# --- the weld spalls at its own pmin -------------------------------------------

#: Impact speed (cm/s): P1 = 3 GPa, where the tension is 7 % weaker than P1.
U0 = 2.0e4
#: Plate thickness (cm) and lattice rows per plate.
PLATE = 1.0
ROWS = 400
#: The plates' own spall limit: none in effect.
BULK_PMIN = -1.0e12


def spall_tension(row, u0):
    """``(P1, P_t)`` of two plates of the material ``row`` meeting at +-``u0``: the shock
    pressure, and the tension where the release waves from the two free surfaces meet.

    The shocked state is at rest; the release from it follows the isentrope
    (``de/drho = P/rho^2``) down to P = 0, reached at the free-surface speed
    ``u_r = int c/rho drho``; the two rarefactions bring the centre back to rest, further
    along the same isentrope by as much again of that integral.
    """
    rho0, c0 = row[RHO0], row[C0]
    us = c0 + row[S] * u0

    def rates(rho, y):  # y = (e, int_rho1^rho c/rho drho)
        p, csq, _ = linear_us_up(rho, y[0], row)
        return [p / rho**2, np.sqrt(csq) / rho]

    def release(rho, y, event):
        event.terminal = True
        sol = solve_ivp(rates, (rho, 0.5 * rho0), y, events=event, rtol=1e-11,
                        atol=[1e-12 * c0**2, 1e-12 * c0])
        return sol.t_events[0][0], sol.y_events[0][0]

    rho_r, state_r = release(rho0 * us / (us - u0), [0.5 * u0**2, 0.0],
                             lambda rho, y: linear_us_up(rho, y[0], row)[0])
    u_r = -state_r[1]
    rho_t, (e_t, _) = release(rho_r, state_r, lambda rho, y: y[1] + 2.0 * u_r)
    return rho0 * us * u0, linear_us_up(rho_t, e_t, row)[0]


def _bulk_row():
    """The plates' material row, as the solver gets it from the spec."""
    spec = sphstudy.parse_spec(_spall_spec(BULK_PMIN))
    return material_table_row(spec, spec.regions["left"])


def test_spall_tension_tends_to_the_shock_pressure_for_weak_waves():
    row = _bulk_row()
    p1, pt = spall_tension(row, 1.0e-4 * AL_EOS["c0"])
    assert pt == pytest.approx(-p1, rel=1e-3)
    p1, pt = spall_tension(row, U0)
    assert -pt < 0.95 * p1  # at U0 the isentrope's curvature matters: P1 is no stand-in


def _spall_spec(weld_pmin):
    """Plates [-PLATE, 0] at +U0 and [0, PLATE] at -U0, a two-row weld between them.

    A layer has one velocity and its rows come from plates moving either way: it starts
    at rest, the velocity of the impact plane from the first instant, so the run stays
    symmetric. The run ends at 2.5 transit times, once the tension at the centre has
    settled (it arrives at about 2).
    """
    spacing = PLATE / ROWS
    return {
        "title": "symmetric impact, spall at the weld",
        "dimension": 1,
        "materials": {"eos": {"bulk": dict(AL_EOS, pmin=BULK_PMIN),
                              "weld": dict(AL_EOS, pmin=weld_pmin)}},
        "regions": {
            "left": {"shape": {"type": "box", "lower": [-PLATE], "upper": [0.0]},
                     "density": AL_EOS["solid_density"], "velocity": [U0], "eos": "bulk"},
            "right": {"shape": {"type": "box", "lower": [0.0], "upper": [PLATE]},
                      "density": AL_EOS["solid_density"], "velocity": [-U0], "eos": "bulk"},
            "weld": {"shape": {"type": "layer", "between": ["left", "right"], "rows": 2},
                     "density": AL_EOS["solid_density"], "eos": "weld"},
        },
        "groups": {"left": ["left"], "right": ["right"]},
        "coupling": {"failure": "pmin", "disconnect_damage": True},
        "particles": {"spacing": spacing},
        "control": {"max_time": 2.5 * PLATE / AL_EOS["c0"]},
        "output": {
            "history": {"interval": 0.0},
            "probes": [{"name": name, "position": [sign * 0.25 * spacing],
                        "variables": ["pressure", "damage"]}
                       for name, sign in (("weld_left", -1), ("weld_right", 1))],
            "snapshots": {"variables": ["damage"]},
        },
    }


@pytest.fixture(scope="module")
def spall():
    """P1, P_t and the three welded runs, by weld strength |pmin| / |P_t|.

    On one thread: a scene of 800 particles gains nothing from threads, and on a busy
    2-core machine the parallel loops' synchronisation made each run 7 times slower.
    """
    p1, pt = spall_tension(_bulk_row(), U0)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        runs = {strength: run(sphstudy.parse_spec(_spall_spec(strength * pt)))
                for strength in (1.03, 0.97, 0.5)}
    finally:
        numba.set_num_threads(threads)
    return p1, pt, runs


def _weld(tree):
    """Time, and the lowest pressure and largest damage of the two weld particles, per sample."""
    probes = [tree[f"probes/{name}"] for name in ("weld_left", "weld_right")]
    regions = tree["snapshots/region"].values
    assert [regions[p.attrs["particle"]] for p in probes] == [2, 2]  # both probes in the weld
    pressure = np.min([p["pressure"].values for p in probes], axis=0)
    damage = np.max([p["damage"].values for p in probes], axis=0)
    return probes[0]["time"].values, pressure, damage


def _cut_pairs(tree):
    return tree["history/interface_pairs"].sel(count="cut").values


def test_a_weld_stronger_than_the_tension_holds_and_sees_it(spall):
    _, pt, runs = spall
    tree = runs[1.03]
    _, pressure, damage = _weld(tree)
    assert tree.attrs["status"] == "completed"
    assert damage.max() < 1.0
    assert pressure.min() == pytest.approx(pt, rel=0.03)
    assert _cut_pairs(tree).max() == 0
    assert abs(tree["history/interface_gap"].values[-1, 0]) < 0.25 * PLATE / ROWS


def test_a_weld_weaker_than_the_tension_spalls_and_the_plates_part(spall):
    _, _, runs = spall
    tree = runs[0.97]
    _, _, damage = _weld(tree)
    assert tree.attrs["status"] == "completed"
    assert damage[-1] == 1.0
    final = tree["snapshots/damage"].values[-1]
    regions = tree["snapshots/region"].values
    assert np.all(final[regions == 2] == 1.0) and np.all(final[regions != 2] == 0.0)
    assert _cut_pairs(tree).max() > 0  # failed particles are cut in tension
    assert tree["history/interface_gap"].values[-1, 0] > PLATE / ROWS


def test_a_much_weaker_weld_fails_earlier(spall):
    _, _, runs = spall
    failed = {}
    for strength in (0.97, 0.5):
        time, _, damage = _weld(runs[strength])
        assert damage[-1] == 1.0
        failed[strength] = time[np.argmax(damage >= 1.0)]
    assert failed[0.5] < failed[0.97]
