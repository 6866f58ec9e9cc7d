"""sphstudy.plotting and ``sphstudy plot`` on a 3D result: slices and projections.

One tiny 3D run (512 particles, 5 steps) made through ``sphstudy run`` serves the module;
2D and 1D results are the synthetic trees of test_plotting.py.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import EllipseCollection
from typer.testing import CliRunner

from sphstudy.cli import app
from sphstudy.plotting import SLICE_SPACINGS, parse_slice, plot_snapshots, view_suffix
from test_plotting import assert_png, make_tree
from tiny_specs import AL_EOS, AL_STRENGTH, write_spec

SPACING = 0.05


def tiny_3d_spec() -> dict:
    """An aluminium box (8 x 8 x 4 particles) hitting another at 200 m/s along x, with
    strength; 5 steps, snapshots of the initial and final states with pressure and stressd."""
    return {
        "title": "tiny 3D block impact",
        "units": "cgs",
        "dimension": 3,
        "materials": {"eos": {"al": dict(AL_EOS)}, "strength": {"al": dict(AL_STRENGTH)}},
        "regions": {
            "flyer": {"shape": {"type": "box", "lower": [-0.2, -0.2, -0.2], "upper": [0.0, 0.2, 0.2]},
                      "density": 2.7, "velocity": [2.0e4, 0.0, 0.0], "eos": "al", "strength": "al"},
            "target": {"shape": {"type": "box", "lower": [0.0, -0.2, -0.2], "upper": [0.2, 0.2, 0.2]},
                       "density": 2.7, "eos": "al", "strength": "al"},
        },
        "groups": {"flyer": ["flyer"], "target": ["target"]},
        "particles": {"spacing": SPACING},
        "smoothing": {"h_inp": 1.5, "h_vary": True},
        "control": {"max_time": 1.0e-5, "max_steps": 5},
        "output": {"snapshots": {"variables": ["pressure", "stressd"]}},
    }


@pytest.fixture(scope="module")
def result_3d(tmp_path_factory):
    directory = tmp_path_factory.mktemp("result_3d")
    spec = write_spec(directory / "cube.yaml", tiny_3d_spec())
    out = directory / "cube.nc"
    run = CliRunner().invoke(app, ["run", str(spec), "-o", str(out), "-q"])
    assert run.exit_code == 0, run.output
    return out


@pytest.fixture(scope="module")
def tree_3d(result_3d):
    with xr.open_datatree(result_3d) as tree:
        yield tree.load()


@pytest.fixture
def cli():
    runner = CliRunner()
    return lambda *args: runner.invoke(app, [str(a) for a in args])


def panels(fig):
    """[(axes, EllipseCollection)] of the visible snapshot panels."""
    out = []
    for ax in fig.axes:
        colls = [c for c in ax.collections if isinstance(c, EllipseCollection)]
        if ax.get_visible() and colls:
            out.append((ax, colls[0]))
    return out


def positions(tree):
    return np.asarray(tree["snapshots"]["position"].values, dtype=float)  # (time, particle, 3)


def test_the_result_is_3d(tree_3d):
    snaps = tree_3d["snapshots"]
    assert snaps.sizes["axis"] == 3 and 500 <= snaps.sizes["particle"] <= 1500
    assert [str(c) for c in snaps["component"].values] == ["xx", "yy", "zz", "xy", "yz", "xz"]
    assert snaps.sizes["time"] == 2


def test_default_is_a_slice_through_z_0(tree_3d):
    fig = plot_snapshots(tree_3d)
    pos = positions(tree_3d)
    half = 0.5 * SLICE_SPACINGS * SPACING
    shown = panels(fig)
    assert len(shown) == 2
    for k, (ax, coll) in enumerate(shown):
        inside = np.abs(pos[k, :, 2]) <= half
        assert inside.sum() > 0  # both layers beside z = 0, at every time: none moved out
        offsets = coll.get_offsets()
        assert len(offsets) == inside.sum()
        np.testing.assert_allclose(np.unique(offsets, axis=0), np.unique(pos[k, inside][:, :2], axis=0))
        assert "slice z = 0 ± 0.0375 cm" in ax.get_title()
    assert shown[0][0].get_ylabel() == "y (cm)"
    assert "x (cm)" in [ax.get_xlabel() for ax, _ in shown]
    # Only the layers at z = +-spacing/2 (the plane lies midway): 2 of the 8 layers.
    assert len(shown[0][1].get_offsets()) == pos.shape[1] // 4


def test_slice_normal_to_x_shows_y_and_z(tree_3d):
    pos = positions(tree_3d)
    for thickness, layers in [(None, 1), (0.12, 3)]:  # 1.5 spacings: the layer at x = 0.025
        fig = plot_snapshots(tree_3d, slice_at=("x", 0.025), thickness=thickness, times=[1.0])
        ((ax, coll),) = panels(fig)
        half = 0.5 * (thickness or SLICE_SPACINGS * SPACING)
        inside = np.abs(pos[-1, :, 0] - 0.025) <= half
        assert len(coll.get_offsets()) == inside.sum() == layers * 64
        np.testing.assert_allclose(coll.get_offsets(), pos[-1, inside][np.argsort(pos[-1, inside, 0],
                                                                                  kind="stable")][:, 1:])
        assert ax.get_xlabel() == "y (cm)" and ax.get_ylabel() == "z (cm)"
        assert f"slice x = 0.025 ± {half:.3g} cm" in ax.get_title()
    fig = plot_snapshots(tree_3d, slice_at="y=-0.1", times=[0.0])  # the string form
    ((ax, coll),) = panels(fig)
    assert ax.get_xlabel() == "x (cm)" and ax.get_ylabel() == "z (cm)"
    assert len(coll.get_offsets()) == np.sum(np.abs(pos[0, :, 1] + 0.1) <= 0.0375) == 128


def test_projection_draws_every_particle_nearest_on_top(tree_3d):
    pos = positions(tree_3d)
    for axis, (h, v), sign, seen in [("z", (0, 1), 1, "+z"), ("y", (0, 2), -1, "-y"),
                                     ("x", (1, 2), 1, "+x")]:
        normal = "xyz".index(axis)
        fig = plot_snapshots(tree_3d, projection=axis)
        for k, (ax, coll) in enumerate(panels(fig)):
            order = np.argsort(sign * pos[k, :, normal], kind="stable")  # far first, near last
            np.testing.assert_allclose(coll.get_offsets(), pos[k][order][:, [h, v]])
            assert f"projection along {axis}, seen from {seen}" in ax.get_title()
        ax = panels(fig)[0][0]
        assert ax.get_ylabel() == f"{'xyz'[v]} (cm)"


def test_colours_in_3d(tree_3d):
    snaps = tree_3d["snapshots"]
    pos = positions(tree_3d)
    fig = plot_snapshots(tree_3d, color="stressd", component="yz", times=[1.0])
    ((ax, coll),) = panels(fig)
    colorbar = next(a for a in fig.axes if a.get_label() == "<colorbar>")
    assert "yz" in colorbar.get_ylabel()
    inside = np.abs(pos[-1, :, 2]) <= 0.0375
    np.testing.assert_allclose(np.sort(coll.get_array()), np.sort(snaps["stressd"].values[-1, inside, 4]))
    with pytest.raises(ValueError, match="xx, yy, zz, xy, yz, xz"):
        plot_snapshots(tree_3d, color="stressd", component="zx")
    fig = plot_snapshots(tree_3d, color="pressure", projection="z")
    assert all(coll.get_array().size == pos.shape[1] for _, coll in panels(fig))
    fig = plot_snapshots(tree_3d, color="group", slice_at=("x", 0.025))  # the target only
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["target"]


def test_bad_views_raise(tree_3d):
    with pytest.raises(ValueError, match="not both"):
        plot_snapshots(tree_3d, slice_at=("z", 0.0), projection="z")
    with pytest.raises(ValueError, match="not to a projection"):
        plot_snapshots(tree_3d, projection="z", thickness=0.1)
    with pytest.raises(ValueError, match="positive"):
        plot_snapshots(tree_3d, thickness=0.0)
    with pytest.raises(ValueError, match="'w' is not one of x, y, z"):
        plot_snapshots(tree_3d, projection="w")
    with pytest.raises(ValueError, match=r"no particle lies within the slice z = 5 .*span z = -0.175"):
        plot_snapshots(tree_3d, slice_at="z=5")
    two_d = make_tree()
    for kwargs in ({"slice_at": ("z", 0.0)}, {"projection": "z"}, {"thickness": 0.1}):
        with pytest.raises(ValueError, match="needs a 3D result; this result is 2D"):
            plot_snapshots(two_d, **kwargs)
    snaps = two_d["snapshots"].to_dataset().isel(axis=[0])
    one_d = xr.DataTree.from_dict({"/": two_d.to_dataset(), "/snapshots": snaps})
    with pytest.raises(ValueError, match="this result is 1D"):
        plot_snapshots(one_d, slice_at="x=0")
    plot_snapshots(one_d)  # unchanged without a view


def test_parse_slice():
    assert parse_slice("z=0") == ("z", 0.0)
    assert parse_slice(" X = -1.5e-2 ") == ("x", -0.015)
    for text, message in [("w=0", "'w' is not one of x, y, z"), ("z=abc", "'abc' is not a number"),
                          ("z", "AXIS=OFFSET"), ("=1", "AXIS=OFFSET"), ("z=", "AXIS=OFFSET"),
                          ("z=nan", "not a finite number")]:
        with pytest.raises(ValueError, match=message):
            parse_slice(text)
    assert view_suffix() == "" and view_suffix("x=0.1") == "_slice_x0.1"
    assert view_suffix(projection="z") == "_projection_z"


def test_cli_plot_3d_views(result_3d, tmp_path, cli):
    out = tmp_path / "figures"
    result = cli("plot", result_3d, "-o", out)
    assert result.exit_code == 0, result.output
    result = cli("plot", result_3d, "--slice", "x=0.025", "--thickness", "0.12", "--color", "pressure",
                 "--history", "total_energy", "-o", out)
    assert result.exit_code == 0, result.output
    result = cli("plot", result_3d, "--projection", "z", "--color", "stressd", "-o", out)
    assert result.exit_code == 0, result.output
    written = sorted(p.name for p in out.glob("*.png"))
    assert written == ["cube_history.png", "cube_snapshots_pressure_slice_x0.025.png",
                       "cube_snapshots_region.png", "cube_snapshots_stressd_projection_z.png"]
    for name in written:
        assert_png(out / name)


@pytest.mark.parametrize("args, message", [
    (["--slice", "w=0"], "--slice: axis 'w' is not one of x, y, z"),
    (["--slice", "z=abc"], "--slice: offset 'abc' is not a number"),
    (["--slice", "z"], "--slice: expected AXIS=OFFSET"),
    (["--slice", "z=0", "--projection", "z"], "--slice and --projection exclude each other"),
    (["--projection", "w"], "--projection: axis 'w' is not one of x, y, z"),
    (["--projection", "z", "--thickness", "0.1"], "--thickness is the slab of a --slice"),
    (["--thickness", "0"], "--thickness: must be a positive length"),
    (["--thickness", "-0.1"], "--thickness: must be a positive length"),
    (["--slice", "z=5"], "no particle lies within the slice z = 5"),
])
def test_cli_plot_bad_views(result_3d, tmp_path, cli, args, message):
    out = tmp_path / "figures"
    result = cli("plot", result_3d, *args, "-o", out)
    assert result.exit_code == 1, result.output
    assert message in " ".join(result.output.split())
    assert "Traceback" not in result.output and not isinstance(result.exception, Exception)
    assert not out.exists()


def test_cli_slice_of_a_2d_result(tmp_path, cli):
    path = tmp_path / "flat.nc"
    make_tree().to_netcdf(path, engine="netcdf4")
    out = tmp_path / "figures"
    for args in (["--slice", "z=0"], ["--projection", "x"], ["--thickness", "0.1"]):
        result = cli("plot", path, *args, "-o", out)
        assert result.exit_code == 1, result.output
        assert "needs a 3D result; this result is 2D" in " ".join(result.output.split())
        assert "Traceback" not in result.output and not isinstance(result.exception, Exception)
        assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["flat.nc"]
