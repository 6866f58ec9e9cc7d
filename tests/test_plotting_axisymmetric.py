"""sphstudy.plotting on an axisymmetric (r-z) result: every particle drawn again at (-r, y).

The result is the synthetic 2D tree of test_plotting.py moved to r >= 0 and marked with
the root attribute ``geometry``; nothing is run.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import xarray as xr

from sphstudy.plotting import plot_result, plot_snapshots
from test_plotting import assert_png, make_tree
from test_plotting_3d import panels

SHIFT = 0.5  # make_tree's blocks start at x = -0.5


def make_rz_tree(geometry: str | None = "axisymmetric") -> xr.DataTree:
    """make_tree's blocks shifted to r >= 0, with root attribute `geometry` (None: none)."""
    tree = make_tree()
    snaps = tree["snapshots"].to_dataset()
    position = snaps["position"].copy(deep=True)
    position[..., 0] += SHIFT
    snaps["position"] = position
    root = tree.to_dataset()
    if geometry is not None:
        root.attrs["geometry"] = geometry
    return xr.DataTree.from_dict({"/": root, "/history": tree["history"].to_dataset(),
                                  "/snapshots": snaps})


@pytest.fixture
def rz_tree() -> xr.DataTree:
    return make_rz_tree()


def positions(tree, k=0):
    return np.asarray(tree["snapshots"]["position"].values[k], dtype=float)


def test_every_particle_is_drawn_again_at_minus_r(rz_tree):
    pos = positions(rz_tree, -1)
    n = len(pos)
    ((ax, coll),) = panels(plot_snapshots(rz_tree, times=[1.0]))
    offsets = np.asarray(coll.get_offsets())
    assert offsets.shape == (2 * n, 2)
    np.testing.assert_array_equal(offsets[:n], pos)
    np.testing.assert_array_equal(offsets[n:], np.column_stack([-pos[:, 0], pos[:, 1]]))
    x0, x1 = ax.get_xlim()
    assert x0 < -pos[:, 0].max() and x1 > pos[:, 0].max() and x0 == pytest.approx(-x1)
    assert ax.get_xlabel() == "r (cm), mirrored" and ax.get_ylabel() == "y (cm)"
    colours = np.asarray(coll.get_facecolor())  # a region keeps its colour in the mirror
    np.testing.assert_array_equal(colours[:n], colours[n:])
    assert len(np.unique(colours, axis=0)) == 3


def test_explicit_limits_are_kept_and_only_what_they_hold_is_drawn(rz_tree):
    """A window draws, and takes the colour scale from, only the particles inside it
    (mirror images included): one flung far away no longer shrinks the picture."""
    limits = ((-0.2, 0.2), (-0.5, 0.5))
    ((ax, coll),) = panels(plot_snapshots(rz_tree, color="pressure", times=[0.0],
                                          ax_limits=limits))
    assert ax.get_xlim() == limits[0] and ax.get_ylim() == limits[1]
    pos = positions(rz_tree)
    both = np.vstack([pos, pos * [-1.0, 1.0]])
    inside = np.all((both >= [-0.2, -0.5]) & (both <= [0.2, 0.5]), axis=1)
    assert 0 < inside.sum() < len(both)
    np.testing.assert_array_equal(np.sort(np.asarray(coll.get_offsets()), axis=0),
                                  np.sort(both[inside], axis=0))
    p = np.asarray(rz_tree["snapshots"]["pressure"].values[0], dtype=float)
    p = np.concatenate([p, p])  # the diverging scale is +-max|p| of what is drawn
    assert coll.norm.vmax == pytest.approx(np.abs(p[inside]).max(), rel=1e-12)
    assert coll.norm.vmax < 0.9 * np.abs(p).max()
    ((_, only_x),) = panels(plot_snapshots(rz_tree, times=[0.0], ax_limits=(limits[0], None)))
    assert len(only_x.get_offsets()) == ((both[:, 0] >= -0.2) & (both[:, 0] <= 0.2)).sum()
    with pytest.raises(ValueError, match="window"):
        plot_snapshots(rz_tree, times=[0.0], ax_limits=((5.0, 6.0), None))


@pytest.mark.parametrize("color, component, column, sign", [
    ("velocity", "x", 0, -1.0), ("velocity", 0, 0, -1.0), ("velocity", "y", 1, 1.0),
    ("stressd", "xy", 3, -1.0), ("stressd", "xx", 0, 1.0), ("stressd", "yy", 1, 1.0),
    ("stressd", "zz", 2, 1.0), ("pressure", None, None, 1.0),
])
def test_components_odd_in_r_change_sign_in_the_mirror(rz_tree, color, component, column, sign):
    field = np.asarray(rz_tree["snapshots"][color].values[-1], dtype=float)
    expected = field if column is None else field[:, column]
    ((_, coll),) = panels(plot_snapshots(rz_tree, color=color, component=component, times=[1.0]))
    values = np.asarray(coll.get_array())
    n = len(expected)
    assert values.shape == (2 * n,)
    np.testing.assert_array_equal(values[:n], expected)
    np.testing.assert_array_equal(values[n:], sign * expected)
    if sign < 0:  # one colour scale over both halves: symmetric about zero
        assert coll.norm.vmin == -coll.norm.vmax == -np.abs(expected).max()


@pytest.mark.parametrize("geometry", ["cartesian", None])
def test_cartesian_results_are_not_mirrored(tmp_path, geometry):
    path = tmp_path / "flat.nc"
    make_rz_tree(geometry).to_netcdf(path, engine="netcdf4")
    pos = positions(make_rz_tree(geometry))
    ((ax, coll),) = panels(plot_snapshots(path, color="stressd", component="xy", times=[0.0]))
    np.testing.assert_array_equal(coll.get_offsets(), pos)
    assert len(coll.get_array()) == len(pos)
    assert ax.get_xlabel() == "x (cm)" and ax.get_xlim()[0] > -0.5 * pos[:, 0].max()  # r >= 0 only


def test_result_file_is_mirrored_and_written(tmp_path):
    path = tmp_path / "rz.nc"
    make_rz_tree().to_netcdf(path, engine="netcdf4")
    ((_, coll),) = panels(plot_snapshots(path, times=[0.0]))
    assert len(coll.get_offsets()) == 2 * len(positions(make_rz_tree()))
    (snapshots, history) = plot_result(path, out_dir=tmp_path / "figures", times=[0.0])
    assert snapshots.name == "rz_snapshots_region.png"
    assert_png(snapshots)
    assert_png(history)


@pytest.mark.parametrize("kwargs", [{"slice_at": "z=0"}, {"projection": "x"}, {"thickness": 0.1}])
def test_slices_and_projections_are_refused(rz_tree, kwargs):
    with pytest.raises(ValueError, match="needs a 3D result; this result is 2D"):
        plot_snapshots(rz_tree, **kwargs)
