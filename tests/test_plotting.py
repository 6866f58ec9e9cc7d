"""sphstudy.plotting on a small synthetic result tree laid out like a real result file."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import EllipseCollection
from matplotlib.image import imread

from sphstudy.plotting import plot_history, plot_result, plot_snapshots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SNAP_TIMES = np.array([0.0, 1.25e-6, 2.5e-6, 3.75e-6, 5.0e-6, 6.25e-6, 7.5e-6, 8.75e-6])
REGIONS = ["flyer", "target", "base"]


def _attrs(units, long_name, **extra):
    return {"units": units, "long_name": long_name, **extra}


def make_tree(status="completed", reason="") -> xr.DataTree:
    """2D: a flyer block (group flyer), a target block (group target), a base in no group."""
    spacing = 0.05
    blocks = []
    for region, (x0, y0) in enumerate([(-0.5, 0.0), (0.0, 0.0), (-0.5, -0.3)]):
        gx, gy = np.meshgrid(np.arange(10) * spacing, np.arange(6) * spacing)
        pts = np.column_stack([gx.ravel() + x0 + spacing / 2, gy.ravel() + y0 + spacing / 2])
        blocks.append((pts, np.full(len(pts), region)))
    pos0 = np.concatenate([b[0] for b in blocks])
    region = np.concatenate([b[1] for b in blocks]).astype(np.int32)
    group = np.array([0, 1, -1], dtype=np.int32)[region]
    n, nt = len(pos0), len(SNAP_TIMES)
    velocity = np.where(region == 0, 2.0e4, 0.0)
    pos = np.stack([pos0 + np.column_stack([velocity * t, np.zeros(n)]) for t in SNAP_TIMES])
    vel = np.stack([np.column_stack([velocity, np.zeros(n)])] * nt)
    pressure = np.stack([np.sin(pos0[:, 0] * 7 + t * 1e6) * 1e9 for t in SNAP_TIMES])
    rng = np.random.default_rng(1)
    stressd = rng.normal(size=(nt, n, 4)) * 1e8
    snapshots = xr.Dataset(
        {
            "position": (("time", "particle", "axis"), pos, _attrs("cm", "particle position")),
            "velocity": (("time", "particle", "axis"), vel, _attrs("cm s-1", "particle velocity")),
            "pressure": (("time", "particle"), pressure, _attrs("dyn cm-2", "pressure")),
            "stressd": (("time", "particle", "component"), stressd,
                        _attrs("dyn cm-2", "deviatoric stress components")),
            "region": (("particle",), region, _attrs("1", "region index of the particle",
                                                     flag_values=np.arange(3),
                                                     flag_meanings=" ".join(REGIONS))),
            "group": (("particle",), group, _attrs("1", "group index of the particle (-1: in no group)",
                                                   flag_meanings="flyer target")),
        },
        coords={"time": ("time", SNAP_TIMES, _attrs("s", "simulated time")),
                "step": ("time", np.arange(nt) * 10),
                "axis": ("axis", np.array(["x", "y"])),
                "component": ("component", np.array(["xx", "yy", "zz", "xy"]))},
    )
    t = np.linspace(0.0, SNAP_TIMES[-1], 50)
    ke = 1e9 * np.exp(-t / 3e-6)
    history = xr.Dataset(
        {
            "kinetic_energy": ("time", ke, _attrs("erg", "total kinetic energy")),
            "internal_energy": ("time", 1e9 - ke, _attrs("erg", "total internal energy")),
            "total_energy": ("time", np.full_like(t, 1e9), _attrs("erg", "total energy")),
            "total_momentum": (("time", "axis"), np.ones((len(t), 2)), _attrs("g cm s-1", "total momentum")),
            "region_kinetic_energy": (("time", "region"), np.column_stack([ke, 0 * ke, 0 * ke]),
                                      _attrs("erg", "kinetic energy of the region")),
            "region_center_of_mass": (("time", "region", "axis"), np.zeros((len(t), 3, 2)),
                                      _attrs("cm", "centre of mass of the region")),
        },
        coords={"time": ("time", t, _attrs("s", "simulated time")),
                "axis": ("axis", np.array(["x", "y"])),
                "region": ("region", np.array(REGIONS))},
    )
    root = xr.Dataset(attrs={"title": "synthetic block impact", "status": status, "reason": reason,
                             "spacing": spacing, "units_system": "cgs"})
    return xr.DataTree.from_dict({"/": root, "/history": history, "/snapshots": snapshots})


@pytest.fixture
def tree() -> xr.DataTree:
    return make_tree()


@pytest.fixture
def result_file(tmp_path, tree):
    path = tmp_path / "run.nc"
    tree.to_netcdf(path, engine="netcdf4")
    return path


def assert_png(path):
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    image = np.round(imread(path)[::3, ::3] * 255).astype(np.uint32)  # every third pixel
    packed = sum(image[..., k] << (8 * k) for k in range(image.shape[-1]))
    assert len(np.unique(packed)) > 10, "image looks blank"


def titles(fig):
    return [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.get_title()]


def test_plot_result_writes_pngs(result_file, tmp_path):
    out = tmp_path / "figures"
    paths = plot_result(result_file, out_dir=out)
    assert paths == [out / "run_snapshots_region.png", out / "run_history.png"]
    for path in paths:
        assert_png(path)
    # Overwrites its own files; other colours and options; default folder beside the result.
    before = paths[1].stat().st_mtime_ns
    again = plot_result(result_file, color="pressure", times=[2.5e-6], history=["region_kinetic_energy"])
    assert again == [tmp_path / "run_snapshots_pressure.png", tmp_path / "run_history.png"]
    for path in again:
        assert_png(path)
    plot_result(result_file, out_dir=out, color="group", times=[0.0], history=["total_energy"])
    assert paths[1].stat().st_mtime_ns >= before and (out / "run_snapshots_group.png").is_file()


def test_colour_by_region_and_group(tree):
    fig = plot_snapshots(tree, color="region")
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == REGIONS
    assert fig.get_suptitle() == "synthetic block impact"
    coll = [c for c in fig.axes[0].collections if isinstance(c, EllipseCollection)][0]
    assert len(np.unique(coll.get_facecolor(), axis=0)) == 3
    assert fig.axes[0].get_aspect() == 1.0
    assert fig.axes[0].get_ylabel() == "y (cm)"
    assert "x (cm)" in [ax.get_xlabel() for ax in fig.axes]

    fig = plot_snapshots(tree, color="group")
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["flyer", "target", "no group"]


def test_colour_by_variable(tree):
    fig = plot_snapshots(tree, color="pressure", times=[0.0])
    colorbars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(colorbars) == 1
    assert "pressure" in colorbars[0].get_ylabel() and "cm-2" in colorbars[0].get_ylabel()
    coll = [c for c in fig.axes[0].collections if isinstance(c, EllipseCollection)][0]
    assert coll.get_array() is not None and coll.get_array().size == tree["snapshots"].sizes["particle"]


def test_missing_variable_names_the_available_ones(tree):
    with pytest.raises(ValueError, match="nonesuch") as info:
        plot_snapshots(tree, color="nonesuch")
    message = str(info.value)
    for name in ("region", "group", "pressure", "stressd", "velocity"):
        assert name in message


def test_tensor_variable_takes_a_component(tree):
    def label(fig):
        return [ax for ax in fig.axes if ax.get_label() == "<colorbar>"][0].get_ylabel()

    assert "xx" in label(plot_snapshots(tree, color="stressd", times=[0.0]))
    fig = plot_snapshots(tree, color="stressd", times=[0.0], component="xy")
    assert "xy" in label(fig)
    values = [c for c in fig.axes[0].collections if isinstance(c, EllipseCollection)][0].get_array()
    np.testing.assert_allclose(np.sort(values), np.sort(tree["snapshots"]["stressd"].values[0, :, 3]))
    assert "y" in label(plot_snapshots(tree, color="velocity", times=[0.0], component="y"))
    with pytest.raises(ValueError, match="xx, yy, zz, xy"):
        plot_snapshots(tree, color="stressd", component="rr")
    with pytest.raises(ValueError, match="scalar"):
        plot_snapshots(tree, color="pressure", component="xx")


def test_times_pick_the_nearest_snapshots(tree):
    fig = plot_snapshots(tree, times=[1.3e-6, 4.9e-6, 1.0])
    assert titles(fig) == ["t = 1.25 us", "t = 5.0 us", "t = 8.75 us"]
    fig = plot_snapshots(tree)  # 8 snapshots: at most 6 panels, first and last included
    shown = titles(fig)
    assert 2 <= len(shown) <= 6
    assert shown[0] == "t = 0.0 us" and shown[-1] == "t = 8.75 us"


def test_status_in_title():
    fig = plot_snapshots(make_tree(status="failed", reason="time step collapsed"))
    title = fig.get_suptitle()
    assert "synthetic block impact" in title and "failed" in title and "time step collapsed" in title


def test_history_curves(tree):
    fig = plot_history(tree, ["region_kinetic_energy"])
    (ax,) = fig.axes
    assert len(ax.get_lines()) == 3
    assert [t.get_text() for t in ax.get_legend().get_texts()] == REGIONS
    assert ax.get_xlabel() == "time (us)" and "(erg)" in ax.get_ylabel()
    np.testing.assert_allclose(ax.get_lines()[0].get_xdata()[-1], SNAP_TIMES[-1] * 1e6)

    fig = plot_history(tree, ["region_center_of_mass", "total_momentum"])
    assert [len(ax.get_lines()) for ax in fig.axes] == [6, 2]
    fig = plot_history(tree)  # default: the energy balance, three curves
    assert sum(len(ax.get_lines()) for ax in fig.axes) == 3


def test_history_unknown_variable(tree):
    with pytest.raises(ValueError, match="nonesuch") as info:
        plot_history(tree, ["kinetic_energy", "nonesuch"])
    assert "region_center_of_mass" in str(info.value) and "total_energy" in str(info.value)


def test_no_pyplot_figures_left(tree):
    import matplotlib.pyplot as plt

    before = len(plt.get_fignums())
    plot_snapshots(tree)
    plot_history(tree)
    assert len(plt.get_fignums()) == before


def test_cli_plot_writes_pngs_and_names_a_missing_variable(tiny_result, tmp_path, cli):
    out, _ = tiny_result
    result = cli("plot", out, "--color", "pressure", "--time", "0", "--time", "5e-6",
                 "--history", "total_energy", "-o", tmp_path)
    assert result.exit_code == 0, result.output
    written = sorted(p.name for p in tmp_path.glob("*.png"))
    assert written == ["tiny_history.png", "tiny_snapshots_pressure.png"]
    for name in written:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = cli("plot", out, "--color", "damage", "-o", tmp_path)
    assert bad.exit_code == 1 and "pressure" in bad.output  # names what is available


def test_a_1d_result_takes_no_vertical_window(tree):
    snaps = tree["snapshots"].to_dataset().isel(axis=[0])
    flat = xr.DataTree.from_dict({"/": tree.to_dataset(), "/snapshots": snaps})
    ax = plot_snapshots(flat, ax_limits=((-0.2, 0.2), None)).axes[0]
    assert ax.get_xlim() == (-0.2, 0.2)
    with pytest.raises(ValueError, match="1D"):
        plot_snapshots(flat, ax_limits=(None, (0.0, 1.0)))


def test_cli_plot_window_is_checked_and_passed_on(tiny_result, tmp_path, cli):
    out, _ = tiny_result
    for args in (("--xlim", "1", "0"), ("--ylim", "0", "nan")):
        bad = cli("plot", out, *args, "-o", tmp_path)
        assert bad.exit_code == 1 and args[0] in bad.output and "MIN < MAX" in bad.output
    assert not list(tmp_path.glob("*.png"))
    empty = cli("plot", out, "--xlim", "50", "60", "-o", tmp_path)
    assert empty.exit_code == 1 and "window" in empty.output
    ok = cli("plot", out, "--xlim", "-1", "1", "--ylim", "-1", "1", "-o", tmp_path)
    assert ok.exit_code == 0, ok.output
