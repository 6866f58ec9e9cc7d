"""Output folders that fail: missing, not a folder, read-only, a disk that fills up.

Each gives one clear line and exit 5, with nothing under the final name; a run stopped
for want of space keeps a restart dump, and resumes to the uninterrupted result.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

import pytest
import xarray as xr

import sphstudy
from sphstudy.runner import loop, partial_path, restart_path
from sphstudy.spec.loading import parse_spec
from test_restart import _assert_same_result
from test_study import write_study
from tiny_specs import tiny_spec, write_spec

CLI = [sys.executable, "-c", "from sphstudy.cli import app; app()"]


def _names(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


@pytest.mark.parametrize("where", ["missing/out.nc", "a-file/out.nc"])
def test_a_result_in_a_missing_folder_or_a_file_is_refused_before_running(
        tmp_path, spec_file, cli, where):
    path = spec_file(tiny_spec())
    (tmp_path / "a-file").write_text("not a folder")
    out = tmp_path / where
    result = cli("run", path, "-o", out, "-q")
    assert result.exit_code == 5, result.output
    reason = "does not exist" if where.startswith("missing") else "is not a folder"
    assert result.output.startswith(f"error: cannot write {out}: ") and reason in result.output
    assert "Traceback" not in result.output
    assert _names(tmp_path) == ["a-file", "spec.yaml"]


def test_a_study_into_a_missing_folder_is_refused(tmp_path, cli):
    path = write_study(tmp_path, [{"field": "coupling.mode", "values": ["partial"]},
                                  {"field": "coupling.factor", "values": [0.0, 0.5]}])
    result = cli("study", path, "-o", tmp_path / "missing" / "study", "-q")
    assert result.exit_code == 5, result.output
    assert "does not exist" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "missing").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path, spec_file, cli):
    path = spec_file(tiny_spec())
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        result = cli("run", path, "-o", folder / "out.nc", "-q")
    finally:
        folder.chmod(0o755)
    assert result.exit_code == 5 and "Permission denied" in result.output
    assert _names(folder) == []


def test_a_folder_that_refuses_files_is_refused(tmp_path, spec_file, cli, monkeypatch):
    """As a read-only folder answers (and as it does for root, who may write anyway)."""
    path = spec_file(tiny_spec())

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "TemporaryFile", refuse)
    result = cli("run", path, "-o", tmp_path / "out.nc", "-q")
    assert result.exit_code == 5, result.output
    assert f"cannot write {tmp_path / 'out.nc'}: Permission denied" in result.output
    assert _names(tmp_path) == ["spec.yaml"]


def test_a_filling_disk_stops_the_run_with_a_dump_and_resume_is_bit_identical(
        tmp_path, spec_file, cli, monkeypatch):
    spec = tiny_spec()
    path = spec_file(spec)
    reference = sphstudy.run(parse_spec(spec))
    checks = []

    def usage(folder):  # plenty of room for 100 checks, then almost none
        checks.append(folder)
        free = 2**40 if len(checks) <= 100 else 2**20
        return SimpleNamespace(free=free)

    monkeypatch.setattr(loop, "DISK_CHECK_INTERVAL", 0.0)
    monkeypatch.setattr(loop.shutil, "disk_usage", usage)
    out = tmp_path / "out.nc"
    result = cli("run", path, "-o", out, "-q")
    assert result.exit_code == 5, result.output
    assert "the disk is nearly full (1.0 MiB free, less than the 32 MiB" in result.output
    assert "stopped at step 101 with a restart dump" in result.output
    assert f"kept {partial_path(out)} and {restart_path(out)}" in result.output
    assert _names(tmp_path) == ["out.nc.part", "out.nc.restart", "spec.yaml"]

    monkeypatch.undo()  # room made
    result = cli("run", path, "-o", out, "--resume", "-q")
    assert result.exit_code == 0, result.output
    with xr.open_datatree(out) as resumed:
        _assert_same_result(reference, resumed)


def _file_size_limit(size: int):
    def limit():  # a write past `size` fails with EFBIG, as one on a full disk fails
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))

    return limit


def test_a_write_that_fails_gives_one_line_and_nothing_under_the_final_name(tmp_path):
    data = tiny_spec(control={"max_time": 5.0e-5},
                     output={"snapshots": {"interval": 1.0e-5}, "restart": {"interval": 5.0e-6}})
    spec_path = write_spec(tmp_path / "spec.yaml", data)
    out = tmp_path / "out.nc"
    run = subprocess.run([*CLI, "run", str(spec_path), "-o", str(out), "-q"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300,
                         preexec_fn=_file_size_limit(300_000))
    assert run.returncode == 5, run.stdout + run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: cannot write {partial_path(out)}: ")
    assert not out.exists()
