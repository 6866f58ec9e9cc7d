"""Every spec in ``studies/`` loads, builds and says where its schema is; the seed scene
is the deck's scene (docs/model.md section 8) and conserves momentum and energy."""

import json
from pathlib import Path

import numpy as np
import pytest

import sphstudy
from sphstudy.runner.scene import build_scene
from sphstudy.fit import load_fit
from sphstudy.study import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"
def _kind(path):
    """Which spec a file is, from the schema its first line names."""
    first = path.read_text().splitlines()[0]
    return next((k for k in ("study", "fit") if f"{k}_spec.schema.json" in first), "run")


SPECS = sorted(p for p in STUDIES.glob("**/*.yaml") if _kind(p) == "run")
STUDY_SPECS = sorted(p for p in STUDIES.glob("**/*.yaml") if _kind(p) == "study")
FIT_SPECS = sorted(p for p in STUDIES.glob("**/*.yaml") if _kind(p) == "fit")


def test_there_are_studies():
    assert len(SPECS) >= 4


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.name)
def test_study_spec_builds(path):
    first = path.read_text().splitlines()[0]
    assert first.startswith("# yaml-language-server: $schema=")
    schema = (path.parent / first.split("=", 1)[1]).resolve()
    assert schema.is_file(), f"{path.name} points at a missing schema {schema}"
    scene = build_scene(sphstudy.load_spec(path))
    assert len(scene.state.m) > 0


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.name)
def test_a_spec_reads_back_from_its_own_dump(path):
    """The spec a result file stores (defaults spelled out) is the same run again."""
    spec = sphstudy.load_spec(path)
    again = sphstudy.parse_spec(json.loads(spec.to_json()))
    assert again.canonical_json() == spec.canonical_json()


@pytest.mark.parametrize("path", STUDY_SPECS, ids=lambda p: p.name)
def test_study_spec_resolves(path):
    assert len(load_study(path).unique_cases()) >= 1


@pytest.mark.parametrize("path", FIT_SPECS, ids=lambda p: p.name)
def test_fit_spec_passes_its_checks(path):
    assert len(load_fit(path).points) >= 1


@pytest.fixture(scope="module")
def seed():
    return sphstudy.load_spec(STUDIES / "seed_scene.yaml")


def test_seed_scene_geometry(seed):
    scene = build_scene(seed)
    x, v, region = scene.state.x, scene.state.v, scene.state.mat
    names = scene.region_names
    dx = scene.spacing
    assert abs(len(x) - seed.particles.nparticles) < 0.01 * seed.particles.nparticles
    proj, cyl, cone = (region == names.index(n) for n in ("projectile", "cylinder", "cone"))
    # cylinder |x| <= 1, -5 <= y <= 0; cone from |x| <= 1 at y = 0 to its apex at (0, 3)
    assert np.all(np.abs(x[cyl, 0]) <= 1) and np.all((x[cyl, 1] >= -5) & (x[cyl, 1] <= 0))
    assert np.all((x[cone, 1] >= 0) & (x[cone, 1] <= 3))
    assert np.all(np.abs(x[cone, 0]) <= (3 - x[cone, 1]) / 3)
    assert x[cone, 1].max() > 3 - 2 * dx and x[cyl, 1].min() < -5 + dx
    # projectile 1.125 <= x <= 1.875, 1.65 <= y <= 1.85, moving at 1 km/s toward -x
    assert np.all((x[proj, 0] >= 1.125) & (x[proj, 0] <= 1.875))
    assert np.all((x[proj, 1] >= 1.65) & (x[proj, 1] <= 1.85))
    np.testing.assert_array_equal(v[proj], np.tile([-1.0e5, 0.0], (proj.sum(), 1)))
    assert not v[~proj].any()
    # first contact with the cone's side about 7 us after the start
    band = cone & (x[:, 1] >= 1.65) & (x[:, 1] <= 1.85)
    gap = x[proj, 0].min() - x[band, 0].max()
    assert 6.0e-6 < gap / 1.0e5 < 7.5e-6


@pytest.mark.slow
def test_seed_scene_conserves_momentum_and_energy(seed):
    """The deck's scene at its 3000 particles over 20 us (the first cone contact and after)."""
    spec = seed.model_copy(update={
        "control": seed.control.model_copy(update={"max_time": 2.0e-5}),
        "output": seed.output.model_copy(update={"restart": seed.output.restart.model_copy(
            update={"interval": None})}),
    })
    tree = sphstudy.run(spec)
    assert tree.attrs["status"] == "completed"
    h = tree["history"].ds
    p = h.total_momentum.values
    p0 = np.linalg.norm(p[0])
    assert np.abs(p - p[0]).max() <= 1e-12 * p0
    e = h.total_energy.values
    assert np.abs(e - e[0]).max() <= 1e-3 * abs(e[0])
    np.testing.assert_array_equal(h.total_mass.values, h.total_mass.values[0])
    # the projectile has hit: kinetic energy went into internal energy
    assert h.internal_energy.values[-1] > 0.05 * e[0]
