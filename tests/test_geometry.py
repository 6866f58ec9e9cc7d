"""Shapes, transforms and the lattice of sphstudy.runner.geometry, in 2D and 3D: exact
measures against lattice counts, containment and velocity under rotations, bounds."""

from __future__ import annotations

from math import pi, sqrt

import numpy as np
import pytest

from sphstudy.runner import geometry
from sphstudy.runner.geometry import Placed, Shape, Transform

R, L = 1.0, 2.0
#: 40 lattice spacings per radius: a few 10^5 points per shape, a few tens of ms each.
SPACING = R / 40


def _surface(kind: str, dim: int) -> float:
    """Perimeter (2D) or surface area (3D) of the shapes below."""
    if dim == 2:
        return {"sphere": 2 * pi * R, "cylinder": 4 * R + 2 * L,
                "cone": 2 * R + 2 * sqrt(R**2 + L**2)}[kind]
    return {"sphere": 4 * pi * R**2, "cylinder": 2 * pi * R * L + 2 * pi * R**2,
            "cone": pi * R * sqrt(R**2 + L**2) + pi * R**2}[kind]


EXACT = {  # (kind, dim): the measure of the shape, written out independently
    ("sphere", 2): pi * R**2, ("cylinder", 2): 2 * R * L, ("cone", 2): R * L,
    ("sphere", 3): 4 / 3 * pi * R**3, ("cylinder", 3): pi * R**2 * L,
    ("cone", 3): pi * R**2 * L / 3,
}


def _shape(kind: str) -> Shape:
    return Shape(kind, {"radius": R} if kind == "sphere" else {"radius": R, "length": L})


def _filled(placed: Placed, dim: int, spacing: float = SPACING, lo=None, hi=None) -> np.ndarray:
    """The lattice points inside a placed shape, from a lattice over [lo, hi] (its bounds)."""
    if lo is None:
        lo, hi = geometry.bounds(placed, dim)
    points = geometry.lattice(lo, hi, spacing)
    return points[geometry.contains(placed, points)]


def _tolerance(kind: str, dim: int, spacing: float) -> float:
    """Relative bound on |count h^d - measure| for a lattice of spacing h.

    Only the lattice cells (side h, centred on the points) that the surface cuts are
    counted wrongly, each by less than half its volume (where the surface is flat across
    a cell, its centre lies on the side holding more than half). A surface of measure S
    cuts about |n|_1 S / h^(d-1) <= sqrt(d) S / h^(d-1) cells, so the count times h^d
    is within sqrt(d)/2 S h of the exact measure."""
    return sqrt(dim) / 2 * _surface(kind, dim) * spacing / EXACT[kind, dim]


@pytest.mark.parametrize("kind, dim", list(EXACT), ids=[f"{k}-{d}D" for k, d in EXACT])
def test_measure_is_exact_and_matches_the_lattice_count(kind, dim):
    shape = _shape(kind)
    exact = geometry.measure(shape, dim)
    assert exact == pytest.approx(EXACT[kind, dim], rel=1e-14)
    count = len(_filled(Placed(shape), dim))
    tolerance = _tolerance(kind, dim, SPACING)
    # a few percent at 40 spacings per radius: well below the 27 % between a round and
    # a square cross-section, or the factor 3/2 between a cone and half a cylinder
    assert tolerance < 0.11
    assert count * SPACING**dim == pytest.approx(exact, rel=tolerance)


def test_box_measure_and_bounds_in_3d():
    box = Shape("box", {"lower": [-0.5, 0.0, 0.25], "upper": [0.5, 0.25, 1.0]})
    assert geometry.measure(box, 3) == pytest.approx(1.0 * 0.25 * 0.75)
    lo, hi = geometry.bounds(Placed(box), 3)
    assert lo.tolist() == [-0.5, 0.0, 0.25] and hi.tolist() == [0.5, 0.25, 1.0]
    # faces at multiples of the spacing fall midway between lattice rows: the count is exact
    assert len(_filled(Placed(box), 3)) == 40 * 10 * 30


def test_a_ring_has_no_measure_outside_2d():
    ring = Shape("ring", {"inner_radius": 0.5, "outer_radius": 1.0})
    assert geometry.measure(ring, 2) == pytest.approx(pi * 0.75)
    with pytest.raises(ValueError, match="ring needs dimension 2"):
        geometry.measure(ring, 3)


def test_local_bounds_of_the_round_shapes_in_3d():
    for kind in ("cylinder", "cone"):
        lo, hi = geometry.bounds(Placed(_shape(kind)), 3)
        assert lo.tolist() == [-R, -L / 2, -R] and hi.tolist() == [R, L / 2, R]
        lo, hi = geometry.bounds(Placed(_shape(kind)), 2)
        assert lo.tolist() == [-R, -L / 2] and hi.tolist() == [R, L / 2]
    lo, hi = geometry.bounds(Placed(_shape("sphere")), 3)
    assert lo.tolist() == [-R] * 3 and hi.tolist() == [R] * 3


def test_the_radius_of_a_cylinder_and_a_cone_is_measured_from_the_y_axis_in_3d():
    # the cone's radius is R (L/2 - y) / L: 0.5 at y = 0, 0.95 at y = -0.9, 0.05 at y = 0.9
    points = np.array([[0.3, 0.0, 0.3],    # r = 0.42: inside both
                       [0.5, 0.0, 0.5],    # r = 0.71: in the cylinder, not in the cone
                       [0.8, 0.0, 0.8],    # r = 1.13: in neither (but inside their bounds)
                       [0.0, -0.9, 0.9],   # r = 0.9 near the cone's base: in both
                       [0.0, 0.9, 0.1],    # r = 0.1 near its apex: in the cylinder only
                       [0.0, 1.1, 0.0]])   # beyond y = L/2: in neither
    assert geometry.contains_local(_shape("cylinder"), points).tolist() == [
        True, True, False, True, True, False]
    assert geometry.contains_local(_shape("cone"), points).tolist() == [
        True, False, False, True, False, False]
    # in 2D the radius is |x|: the corner (0.8, 0) of the square cross-section is inside
    assert geometry.contains_local(_shape("cylinder"), np.array([[0.8, 0.0]])).tolist() == [True]


def _rotate(*angles: float) -> Transform:
    return Transform("rotate", tuple(angles))


def _translate(*shift: float) -> Transform:
    return Transform("translate", tuple(shift))


def test_a_cylinder_rotated_90_degrees_about_x_lies_along_z():
    cylinder = Shape("cylinder", {"radius": 0.5, "length": 4.0})
    placed = Placed(cylinder, (_rotate(90.0, 0.0, 0.0),))
    named = np.array([[0.0, 0.0, 1.9],    # far along +z: inside
                      [0.0, 0.0, -1.9],   # and along -z
                      [0.0, 1.9, 0.0],    # along y, the old axis: outside
                      [0.0, 0.4, 0.0],    # y is now a radial direction
                      [0.4, 0.0, 0.0],
                      [0.4, 0.4, 0.0],    # r = 0.57 in the x-y plane: outside
                      [0.0, 0.0, 2.1]])   # beyond the end cap: outside
    assert geometry.contains(placed, named).tolist() == [True, True, False, True, True,
                                                          False, False]
    rng = np.random.default_rng(0)
    points = rng.uniform(-2.2, 2.2, size=(20_000, 3))
    expected = (points[:, 0]**2 + points[:, 1]**2 <= 0.25) & (np.abs(points[:, 2]) <= 2.0)
    assert np.array_equal(geometry.contains(placed, points), expected)
    lo, hi = geometry.bounds(placed, 3)
    assert np.allclose(lo, [-0.5, -0.5, -2.0]) and np.allclose(hi, [0.5, 0.5, 2.0])


def test_rotation_then_translation_moves_the_shape_in_3d():
    # rotate about y by 90: the cone's axis stays y; then about z by -90: y turns to +x
    placed = Placed(_shape("cone"), (_rotate(0.0, 90.0, -90.0), _translate(1.0, 2.0, 3.0)))
    base_centre, apex_side = [0.0 - L / 2 + 1.0 + 0.01, 2.0, 3.0], [L / 2 + 1.0 - 0.01, 2.0, 3.0]
    off_axis = [1.0, 2.0 + 0.4, 3.0 + 0.4]  # r = 0.57 at the cone's middle (radius 0.5)
    inside = geometry.contains(placed, np.array([base_centre, apex_side, off_axis]))
    assert inside.tolist() == [True, True, False]


def test_velocity_turns_with_the_rotations_in_3d():
    def turned(velocity, *transforms):
        return geometry.rotate_velocity(velocity, transforms, 3)

    assert turned([0.0, 1.0, 0.0], _rotate(90.0, 0.0, 0.0)).tolist() == [0.0, 0.0, 1.0]
    assert turned([0.0, 0.0, 1.0], _rotate(0.0, 90.0, 0.0)).tolist() == [1.0, 0.0, 0.0]
    assert turned([1.0, 0.0, 0.0], _rotate(0.0, 0.0, 90.0)).tolist() == [0.0, 1.0, 0.0]
    # one step [ax, ay, az] is x, then y, then z: the same as three steps in that order
    v = [0.3, -1.2, 2.5]
    one = turned(v, _rotate(30.0, -45.0, 70.0), _translate(5.0, 5.0, 5.0))
    three = turned(v, _rotate(30.0, 0.0, 0.0), _rotate(0.0, -45.0, 0.0), _rotate(0.0, 0.0, 70.0))
    assert np.allclose(one, three)
    assert np.linalg.norm(one) == pytest.approx(np.linalg.norm(v))
    # x then z, not z then x: (0, 1, 0) goes to z and stays there
    assert turned([0.0, 1.0, 0.0], _rotate(90.0, 0.0, 90.0)).tolist() == [0.0, 0.0, 1.0]
    assert turned([1.0, 0.0, 0.0], _rotate(90.0, 0.0, 90.0)).tolist() == [0.0, 1.0, 0.0]
    # and in 2D the same rotation about z restricted to the plane
    assert geometry.rotate_velocity([1.0, 0.0, 0.0], (_rotate(0.0, 0.0, 90.0),), 2).tolist() == [
        0.0, 1.0]


@pytest.mark.parametrize("kind", ["cylinder", "cone", "sphere"])
def test_bounds_of_a_rotated_shape_hold_all_its_points(kind):
    steps = (_rotate(30.0, 45.0, 60.0), _translate(1.0, -2.0, 0.5), _rotate(0.0, 0.0, 20.0))
    placed = Placed(_shape(kind), steps)
    lo, hi = geometry.bounds(placed, 3)
    # a coarse lattice over a box surely larger than the shape: its circumscribed ball
    spacing = R / 20
    _, centre = geometry._affine(steps, 3)
    reach = sqrt(R**2 + (L / 2) ** 2)
    points = _filled(placed, 3, spacing, centre - reach - spacing, centre + reach + spacing)
    assert len(points) * spacing**3 == pytest.approx(EXACT[kind, 3],  # the whole shape
                                                     rel=_tolerance(kind, 3, spacing))
    assert np.all(points >= lo) and np.all(points <= hi)


def test_fill_in_3d_gives_each_point_to_one_region():
    block = Placed(Shape("box", {"lower": [-0.5, -0.5, -0.5], "upper": [0.5, 0.5, 0.5]}))
    ball = Placed(Shape("sphere", {"radius": 0.25}))
    points, owner, conflicts = geometry.fill([block, ball], 3, SPACING, [0, 1])
    assert conflicts == [] and len(points) == 40**3
    assert np.array_equal(owner == 1, np.sum(points**2, axis=1) <= 0.25**2)
    _, _, conflicts = geometry.fill([block, ball], 3, SPACING, [0, 0])
    assert conflicts == [(0, 1)]
