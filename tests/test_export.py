"""`sphstudy export RESULT --format vtu`: one VTU file per snapshot and a PVD series, read
back with meshio and compared exactly with the result's snapshots."""

from __future__ import annotations

import errno
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from sphstudy.cli import app
from sphstudy.io.export import ExportRefused, NotAResult, export
from tiny_specs import tiny_1d_spec, tiny_spec, write_spec

SLOT = {"x": 0, "y": 1, "z": 2}


def _run(directory: Path, name: str, data: dict) -> Path:
    out = directory / f"{name}.nc"
    result = CliRunner().invoke(app, ["run", str(write_spec(directory / f"{name}.yaml", data)),
                                      "-o", str(out), "-q"])
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Result files of a tiny 2D run (strength, a tensor, an integer variable) and a 1D
    one, three snapshots each."""
    directory = tmp_path_factory.mktemp("export_results")
    two = tiny_spec(control={"max_time": 2.5e-6}, output={"snapshots": {
        "variables": ["pressure", "density", "stressd", "nn_per_point"]}})
    one = tiny_1d_spec(control={"max_time": 5.0e-7}, output={"snapshots": {
        "interval": 2.5e-7, "variables": ["pressure", "density"]}})
    return {"2d": _run(directory, "planar2d", two), "1d": _run(directory, "rod1d", one)}


def _pvd(path: Path) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.find("Collection")]


def _expected_tensor(values: np.ndarray, labels: list[str]) -> np.ndarray:
    """(n, 9) row-major 3x3 symmetric matrices from components named like ``xy``."""
    out = np.zeros((len(values), 3, 3), dtype=values.dtype)
    for c, label in enumerate(labels):
        i, j = SLOT[label[0]], SLOT[label[1]]
        out[:, i, j] = out[:, j, i] = values[:, c]
    return out.reshape(-1, 9)


def _check_series(folder: Path, stem: str, result: Path | xr.DataTree) -> None:
    """Every VTU file of ``folder`` against the snapshots of ``result``, exactly."""
    tree = xr.open_datatree(result) if isinstance(result, Path) else result
    snaps = tree["snapshots"].to_dataset()
    times = snaps["time"].values
    entries = _pvd(folder / f"{stem}.pvd")
    assert [t for t, _ in entries] == list(times)  # every time, in order, exactly
    assert list(np.diff(times) > 0) == [True] * (len(times) - 1)
    files = [name for _, name in entries]
    assert files == [f"{stem}_{k:04d}.vtu" for k in range(len(times))]
    assert sorted(p.name for p in folder.iterdir()) == sorted([*files, f"{stem}.pvd"])
    n = snaps.sizes["particle"]
    axes = [str(a) for a in snaps["axis"].values]
    expected_names = {name for name, v in snaps.data_vars.items()
                      if "particle" in v.dims and name != "position"} | {"particle"}
    for k, name in enumerate(files):
        mesh = meshio.read(folder / name)
        snap = snaps.isel(time=k)
        # points: the positions, zeros in the axes the run does not have
        points = np.zeros((n, 3))
        for a, axis in enumerate(axes):
            points[:, SLOT[axis]] = snap["position"].values[:, a]
        np.testing.assert_array_equal(mesh.points, points, strict=True)
        assert [(c.type, c.data.tolist()) for c in mesh.cells] == \
            [("vertex", [[i] for i in range(n)])]
        assert set(mesh.point_data) == expected_names
        for var, got in mesh.point_data.items():
            if var == "particle":
                np.testing.assert_array_equal(got, np.arange(n), strict=True)
                continue
            values = snap[var].values
            assert got.dtype == values.dtype, var
            extra = [d for d in snap[var].dims if d != "particle"]
            if not extra:
                np.testing.assert_array_equal(got, values, strict=True)
            elif extra == ["axis"]:
                want = np.zeros((n, 3), dtype=values.dtype)
                for a, axis in enumerate(axes):
                    want[:, SLOT[axis]] = values[:, a]
                np.testing.assert_array_equal(got, want, strict=True)
            else:
                labels = [str(c) for c in snaps[extra[0]].values]
                np.testing.assert_array_equal(got, _expected_tensor(values, labels), strict=True)
        assert mesh.point_data["region"].dtype == mesh.point_data["group"].dtype == np.int32
    if isinstance(result, Path):
        tree.close()


@pytest.mark.parametrize("dim", ["2d", "1d"])
def test_vtu_files_match_the_snapshots_exactly(results, cli, tmp_path, dim):
    result = tmp_path / results[dim].name
    result.write_bytes(results[dim].read_bytes())
    outcome = cli("export", result)
    assert outcome.exit_code == 0, outcome.output
    folder = tmp_path / f"{result.stem}_vtu"  # the default: beside the result
    assert outcome.output == f"{folder}: 3 snapshot files and {result.stem}.pvd\n"
    _check_series(folder, result.stem, result)


def test_symmetric_tensor_is_nine_components_row_by_row(results, tmp_path):
    """stressd (xx yy zz xy) of the 2D run as the 3x3 matrix: xy on both sides of the
    diagonal, xz and yz zero (plane strain)."""
    export(results["2d"], tmp_path / "out")
    with xr.open_datatree(results["2d"]) as tree:
        s = tree["snapshots"]["stressd"].isel(time=-1)
        xx, yy, zz, xy = (s.sel(component=c).values for c in ("xx", "yy", "zz", "xy"))
    got = meshio.read(tmp_path / "out" / "planar2d_0002.vtu").point_data["stressd"]
    zero = np.zeros_like(xx)
    np.testing.assert_array_equal(got, np.stack([xx, xy, zero, xy, yy, zero, zero, zero, zz], 1))
    assert np.any(xy != 0)


def test_a_3d_tree_needs_no_special_case(tmp_path):
    """A result with 3 axes and 6 tensor components (in an order of their own) exports
    the same way, through the Python API on an opened tree."""
    rng = np.random.default_rng(1)
    n, labels = 5, ["xx", "yy", "zz", "xy", "yz", "zx"]
    ds = xr.Dataset(
        {"position": (("time", "particle", "axis"), rng.random((2, n, 3))),
         "velocity": (("time", "particle", "axis"), rng.random((2, n, 3))),
         "stressd": (("time", "particle", "component"), rng.random((2, n, 6))),
         "damage": (("time", "particle"), rng.random((2, n)).astype(np.float32)),
         "region": (("particle",), np.zeros(n, np.int32)),
         "group": (("particle",), -np.ones(n, np.int32))},
        coords={"time": [0.0, 1.5e-6], "axis": ["x", "y", "z"], "component": labels})
    tree = xr.DataTree.from_dict({"/snapshots": ds})
    paths = export(tree, tmp_path / "cube_vtu")
    assert [p.name for p in paths] == ["cube_0000.vtu", "cube_0001.vtu", "cube.pvd"]
    _check_series(tmp_path / "cube_vtu", "cube", tree)
    got = meshio.read(paths[1]).point_data["stressd"]
    np.testing.assert_array_equal(got[:, 2], ds["stressd"].values[1, :, 5])  # xz from zx
    np.testing.assert_array_equal(got[:, 5], ds["stressd"].values[1, :, 4])  # yz


def test_pvd_names_units_and_meanings(results, tmp_path):
    export(results["2d"], tmp_path / "out")
    text = (tmp_path / "out" / "planar2d.pvd").read_text(encoding="utf-8")
    for line in ("timestep [s]", "points [cm]", "pressure [dyn cm-2]", "velocity [cm s-1]",
                 "stressd [dyn cm-2]", "xx xy xz yx yy yz zx zy zz", "0 flyer, 1 target"):
        assert line in text, line
    assert "--" not in text.split("<!--", 1)[1].split("-->", 1)[0]


def test_not_a_result_is_one_line_and_writes_nothing(cli, tmp_path):
    (tmp_path / "text.nc").write_text("not netCDF")
    (tmp_path / "hdf.nc").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(100))
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(tmp_path / "plain.nc")  # no snapshots
    before = sorted(tmp_path.iterdir())
    for name in ("text.nc", "hdf.nc", "plain.nc", "missing.nc"):
        outcome = cli("export", tmp_path / name)
        assert outcome.exit_code == 1, outcome.output
        assert outcome.output.startswith(f"error: {tmp_path / name}: ")
        assert len(outcome.output.strip().splitlines()) == 1 and "Traceback" not in outcome.output
        assert sorted(tmp_path.iterdir()) == before
    with pytest.raises(NotAResult, match="no /snapshots group"):
        export(tmp_path / "plain.nc", tmp_path / "out")


def test_existing_output_is_refused_unless_force(results, cli, tmp_path):
    out = tmp_path / "out"
    assert cli("export", results["2d"], "-o", out).exit_code == 0
    (out / "stale.vtu").write_text("an earlier export's")
    outcome = cli("export", results["2d"], "-o", out)
    assert outcome.exit_code == 1
    assert outcome.output == f"error: {out} exists; pass --force to replace it\n"
    assert (out / "stale.vtu").exists()
    outcome = cli("export", results["2d"], "-o", out, "--force")
    assert outcome.exit_code == 0, outcome.output
    assert not (out / "stale.vtu").exists()
    _check_series(out, "planar2d", results["2d"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no leftovers beside it


def test_force_never_replaces_a_folder_that_is_not_an_export(results, cli, tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    outcome = cli("export", results["2d"], "-o", tmp_path, "--force")
    assert outcome.exit_code == 1 and "is not replaced, even with --force" in outcome.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
    (tmp_path / "file").write_text("a file")
    outcome = cli("export", results["2d"], "-o", tmp_path / "file", "--force")
    assert outcome.exit_code == 1 and "not a folder" in outcome.output
    with pytest.raises(ExportRefused):
        export(results["2d"], tmp_path, force=True)


def test_unwritable_output_exits_5(results, cli, tmp_path):
    outcome = cli("export", results["2d"], "-o", tmp_path / "missing" / "out")
    assert outcome.exit_code == 5, outcome.output
    assert outcome.output == (f"error: cannot write {tmp_path / 'missing' / 'out'}: folder "
                              f"{tmp_path / 'missing'} does not exist\n")


def test_format_takes_only_vtu(results, cli, tmp_path):
    assert cli("export", results["2d"], "--format", "vtk", "-o", tmp_path / "o").exit_code == 2
    assert cli("export", results["2d"], "--format", "vtu", "-o", tmp_path / "o").exit_code == 0


@pytest.mark.parametrize("error, code", [(OSError(errno.ENOSPC, "No space left on device"), 5),
                                         (RuntimeError("boom"), 70), (KeyboardInterrupt(), 130)])
@pytest.mark.parametrize("earlier", [False, True])
def test_failure_in_the_middle_leaves_no_partial_series(results, cli, tmp_path, monkeypatch,
                                                        error, code, earlier):
    out = tmp_path / "out"
    if earlier:  # an earlier export, which a failed --force keeps
        assert cli("export", results["2d"], "-o", out).exit_code == 0
        kept = {p.name: p.read_bytes() for p in out.iterdir()}
    write, calls = meshio.write, []

    def failing(*args, **kwargs):
        calls.append(args[0])
        if len(calls) == 2:
            raise error
        return write(*args, **kwargs)

    monkeypatch.setattr(meshio, "write", failing)
    outcome = cli("export", results["2d"], "-o", out, "--force")
    assert outcome.exit_code == code, outcome.output
    assert len(calls) == 2 and len(outcome.output.strip().splitlines()) == 1
    if code == 5:  # named under its final name
        assert outcome.output == ("error: cannot write "
                                  f"{out / 'planar2d_0001.vtu'}: No space left on device\n")
    if earlier:
        assert {p.name: p.read_bytes() for p in out.iterdir()} == kept
        assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    else:
        assert list(tmp_path.iterdir()) == []  # no folder under the final name, no temporary
