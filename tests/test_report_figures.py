"""The figures of `sphstudy report` from small synthetic study datasets (no SPH runs):
a panel per named case, colour by method, line style by h/dx, no two curves of a panel
alike, the order p at each convergence line's end, and factor-free coupling modes as
reference lines (sphstudy.study.report, sphstudy.verify.convergence)."""

from collections import defaultdict

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_hex

from sphstudy.study.report import (
    CurveStyles,
    plot_curves,
    plot_error_vs_time,
    plot_metrics,
    write_report,
)
from sphstudy.verify.convergence import convergence_lines, convergence_table

CASES = ("hydro", "strength", "elastic")
SPACING = np.array([0.02, 0.01, 0.005, 0.0025])


def verification(cases=CASES, correction=True, h_name="h_inp", measures=("error_l1",),
                 with_time=False):
    """Errors 0.3 spacing^p over case x spacing x kernel x h (x gradient_correction),
    a different p per line; the wall time ~ spacing^-1.5."""
    dims = ["case", "spacing", "kernel", h_name] + (["gradient_correction"] if correction else [])
    coords = {"case": list(cases), "spacing": SPACING, "kernel": ["cubic_spline", "wendland_c2"],
              h_name: np.array([1.5, 2.0])}
    if correction:
        coords["gradient_correction"] = np.array([False, True])
    shape = [len(coords[d]) for d in dims]
    order = 0.5 + np.random.default_rng(1).random([n for d, n in zip(dims, shape) if d != "spacing"])
    order = np.expand_dims(order, 1)
    s = SPACING.reshape([1, -1] + [1] * (len(dims) - 2))
    data = {"status": (dims, np.full(shape, "completed")),
            "wall_time": (dims, np.broadcast_to(1e-4 / s**1.5, shape).copy()),
            "case_key": (dims, np.arange(np.prod(shape)).reshape(shape).astype(str))}
    for k, m in enumerate(measures):
        data[m] = (dims, (k + 1) * 0.3 * s**order)
    ds = xr.Dataset(data, coords=coords, attrs={"title": "synthetic verification"})
    if with_time:
        t = np.linspace(0.0, 1.0, 11)
        ds = ds.assign_coords(time=t)
        ds["probe_velocity"] = ds["error_l1"] * xr.DataArray(t, dims="time")
    return ds


def coupling(cases=None):
    """mode x factor with the case keys of a real study: welded is one run at every
    factor (partial at 0), disconnected one (partial at 1)."""
    modes = ["welded", "partial", "disconnected"]
    factor = np.array([-1.0, 0.0, 0.25, 0.5, 1.0, 2.0])
    key = np.empty((3, len(factor)), dtype=object)
    gap = np.zeros((3, len(factor)))
    for j, f in enumerate(factor):
        key[0, j], key[2, j] = "w", "d"
        key[1, j] = {0.0: "w", 1.0: "d"}.get(f, f"p{f}")
        gap[2, j] = 0.25
        gap[1, j] = {0.0: 0.0, 1.0: 0.25}.get(f, 0.2 * f)
    t = np.linspace(0.0, 1e-5, 21)
    dims = ["mode", "factor"]
    ds = xr.Dataset({"status": (dims, np.full(key.shape, "completed")),
                     "case_key": (dims, key.astype(str)),
                     "final_interface_gap": ((*dims, "group_pair"), gap[..., None]),
                     "final_interface_coupled_fraction": ((*dims, "group_pair"), 1 - gap[..., None]),
                     "interface_gap": ((*dims, "time", "group_pair"),
                                       gap[:, :, None, None] * (t / t[-1])[None, None, :, None])},
                    coords={"mode": modes, "factor": factor, "time": t, "group_pair": ["a-b"]},
                    attrs={"title": "synthetic coupling"})
    if cases:
        ds = xr.concat([ds.assign(case_key=ds["case_key"] + c) for c in cases], dim="case")
        ds = ds.assign_coords(case=list(cases)).transpose("case", "mode", "factor", ...)
    return ds


def _look(line):
    """What tells a curve from another: colour, dash pattern, marker."""
    return (to_hex(line.get_color()), line.get_linestyle(), line._unscaled_dash_pattern,
            str(line.get_marker()))


def _parts(label):
    return dict(part.split("=", 1) for part in label.split(", "))


def _assert_unique_looks(fig):
    for ax in fig.axes:
        looks = [_look(line) for line in ax.get_lines()]
        assert len(looks) == len(set(looks)), ax.get_title()


def test_error_vs_time_has_a_panel_per_case_and_unique_looks():
    ds = verification()
    fig = plot_error_vs_time(ds)
    assert len(fig.axes) == len(CASES)
    assert [ax.get_title().split("\n")[0] for ax in fig.axes] == [f"case={c}" for c in CASES]
    _assert_unique_looks(fig)
    colour, style = defaultdict(set), defaultdict(set)
    for ax in fig.axes:
        assert len(ax.get_lines()) == 8  # 2 kernels x 2 h x correction on/off
        for line in ax.get_lines():
            parts = _parts(line.get_label())
            assert "case" not in parts  # the panel names the case
            method = (parts["kernel"], parts["gradient_correction"])
            colour[method].add(to_hex(line.get_color()))
            style[parts["h/dx"]].add(line._unscaled_dash_pattern)
    assert len(colour) == 4 and all(len(c) == 1 for c in colour.values())
    assert len({c for cs in colour.values() for c in cs}) == 4  # methods tell apart
    assert len(style) == 2 and all(len(s) == 1 for s in style.values())
    assert len({s for ss in style.values() for s in ss}) == 2
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "kernel=cubic_spline, gradient_correction=on" in legend and "h/dx=1.5" in legend
    assert not any(c in text for text in legend for c in CASES)


def test_error_vs_time_writes_the_fitted_order_at_each_line_end():
    ds = verification(measures=("error_l1", "error_plateau"))
    fig = plot_error_vs_time(ds)
    assert len(fig.axes) == len(CASES) * 2  # a row per case, a column per measure
    lines = convergence_lines(ds)
    for ax, m in zip(fig.axes, ["error_l1", "error_plateau"] * len(CASES)):
        notes = [t for t in ax.texts if t.get_text().startswith("p = ")]
        assert len(notes) == len(ax.get_lines()) == 8
        for curve in ax.get_lines():
            fitted = [ln for ln in lines if np.allclose(ln.errors[m], curve.get_ydata())]
            assert len(fitted) == 1
            end = (curve.get_xdata()[-1], curve.get_ydata()[-1])  # the finest spacing
            note = [t for t in notes if np.allclose(t.xy, end)]
            assert len(note) == 1
            assert float(note[0].get_text().split("=")[1]) == pytest.approx(
                fitted[0].order[m], abs=0.005)
            assert note[0].get_color() == curve.get_color()


@pytest.mark.parametrize("h_name", ["h_inp", "smoothing_h_inp"])
def test_error_vs_time_without_the_correction_axis(h_name):
    """Datasets from before the gradient_correction axis: colour by kernel alone."""
    fig = plot_error_vs_time(verification(correction=False, h_name=h_name))
    assert len(fig.axes) == len(CASES)
    _assert_unique_looks(fig)
    looks = {_look(line) for ax in fig.axes for line in ax.get_lines()}
    assert len(looks) == 4
    assert len({c for c, *_ in looks}) == 2 and len({d for _, _, d, _ in looks}) == 2
    assert all(line.get_label().endswith(("h/dx=1.5", "h/dx=2"))
               for ax in fig.axes for line in ax.get_lines())


def test_one_case_is_one_panel():
    fig = plot_error_vs_time(verification(cases=("hydro",)))
    assert len(fig.axes) == 1 and len(fig.axes[0].get_lines()) == 8
    _assert_unique_looks(fig)


def test_convergence_table_shows_the_correction_as_part_of_the_method(tmp_path):
    path = tmp_path / "study.nc"
    verification(cases=("hydro",)).to_netcdf(path)  # booleans survive netCDF
    with xr.open_dataset(path) as ds:
        table = convergence_table(ds)
        assert plot_error_vs_time(ds) is not None
    heads = [str(c.header) for c in table.columns]
    assert heads[:5] == ["case", "kernel", "h_inp", "gradient_correction", "measure"]
    column = {h: list(c._cells) for h, c in zip(heads, table.columns)}
    assert column["gradient_correction"] == ["off", "on"] * 4
    assert table.row_count == 8 and "error at 1 s" in heads and "order p" in heads
    old = convergence_table(verification(cases=("hydro",), correction=False))
    assert "gradient_correction" not in [str(c.header) for c in old.columns]


@pytest.mark.parametrize("cases", [None, ("a", "b")])
def test_factor_free_modes_are_reference_lines(cases):
    ds = coupling(cases)
    fig = plot_metrics(ds)
    n = len(cases or [None])
    assert len(fig.axes) == 2 * n  # a row per metric, a column per case
    for ax in fig.axes:
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert set(lines) == {"mode=welded (every factor)", "mode=partial",
                              "mode=disconnected (every factor)"}
        for mode in ("welded", "disconnected"):
            ref = lines[f"mode={mode} (every factor)"]
            assert list(ref.get_xdata()) == [0, 1]  # across the axis
            assert ref.get_transform() == ax.get_yaxis_transform()
            assert len(set(ref.get_ydata())) == 1 and str(ref.get_marker()) in ("None", "")
            assert any(mode in t.get_text() for t in ax.texts)  # labelled on the panel
        partial = lines["mode=partial"]
        assert len(partial.get_xdata()) == ds.sizes["factor"] and partial.get_marker() == "o"
        _assert_unique_looks(fig)
    wide = [line for line in fig.axes[0].get_lines() if "welded" in line.get_label()][0]
    assert wide.get_ydata()[0] == 0.0


def test_curves_have_a_panel_per_case_and_unique_looks():
    ds = verification(with_time=True)
    fig = plot_curves(ds, "probe_velocity")
    assert len(fig.axes) == len(CASES)
    _assert_unique_looks(fig)
    colour = defaultdict(set)
    for ax in fig.axes:
        assert len(ax.get_lines()) == 8 * len(SPACING)
        for line in ax.get_lines():
            parts = _parts(line.get_label())
            colour[parts["kernel"], parts["gradient_correction"]].add(to_hex(line.get_color()))
    assert all(len(c) == 1 for c in colour.values()) and len(colour) == 4


def test_curves_name_a_shared_run_by_its_most_general_case():
    fig = plot_curves(coupling(), "interface_gap")
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert labels[0] == "mode=welded" and "mode=disconnected" in labels
    assert "mode=partial, factor=1" not in labels and "mode=partial, factor=0" not in labels
    assert len(labels) == 6
    _assert_unique_looks(fig)


def test_more_methods_than_colours_still_look_different():
    n = 25
    ds = xr.Dataset({"status": (("kernel", "time"), np.full((n, 3), "completed")),
                     "gap": (("kernel", "time"), np.arange(3 * n, dtype=float).reshape(n, 3))},
                    coords={"kernel": [f"k{i}" for i in range(n)], "time": [0.0, 1.0, 2.0]})
    ds["status"] = ds["status"].isel(time=0)
    fig = plot_curves(ds, "gap")
    assert len(fig.axes[0].get_lines()) == n
    _assert_unique_looks(fig)
    assert len(fig.legends[0].get_texts()) == n  # every curve named
    styles = CurveStyles(ds, [{"kernel": i} for i in range(n)])
    assert not styles.factorised


def test_write_report_draws_a_verification_study(tmp_path):
    paths = write_report(verification(with_time=True), tmp_path)
    names = {p.name for p in paths}
    assert {"error_vs_time.png", "probe_velocity_vs_time.png"} <= names
    assert all(p.stat().st_size > 10_000 for p in paths)
