"""Every spec in ``studies/`` loads, builds and says where its schema is; the seed scene
is the deck's scene (docs/model.md section 8) and conserves momentum and energy."""

import json
import pickle
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import sphstudy
from sphstudy.runner.scene import build_scene
from sphstudy.fit import load_fit
from sphstudy.spec import SpecError
from sphstudy.spec.loading import file_kind
from sphstudy.study import MAX_CASES, TooManyCases, load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"
def _kind(path):
    return file_kind(yaml.safe_load(path.read_text()))


SPECS = sorted(p for p in STUDIES.glob("**/*.yaml") if _kind(p) == "run")
STUDY_SPECS = sorted(p for p in STUDIES.glob("**/*.yaml") if _kind(p) == "study")
FIT_SPECS = sorted(p for p in STUDIES.glob("**/*.yaml") if _kind(p) == "fit")


def test_there_are_studies():
    assert len(SPECS) >= 4


@pytest.mark.parametrize("path", sorted(STUDIES.glob("**/*.yaml")), ids=lambda p: p.name)
def test_every_spec_file_names_the_schema_of_its_kind(path):
    first = path.read_text().splitlines()[0]
    assert first.startswith("# yaml-language-server: $schema=")
    assert first.endswith(f"/{_kind(path)}_spec.schema.json")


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


# --- the fuzzed boundary (issue 13; tests/test_fuzz_specs.py) ---------------------

PLANAR = STUDIES / "planar_al_al.yaml"


def _study(tmp_path, axes, **more):
    """A study over `studies/planar_al_al.yaml` (900 particles) written to tmp_path."""
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({"base": str(PLANAR), "axes": axes, **more}))
    return path


def _refused(path, **options):
    """The SpecError loading `path` raises, within the 2 s any input may take."""
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_study(path, **options)
    assert time.perf_counter() - start < 2.0
    return info.value


def _max_time_axis(num):
    return [{"field": "control.max_time", "linspace": {"start": 1e-6, "stop": 2e-6, "num": num}}]


def test_more_cases_than_the_caller_allows_are_counted_not_made(tmp_path):
    path = _study(tmp_path, _max_time_axis(12_345))
    error = _refused(path, max_cases=10_000)
    assert isinstance(error, TooManyCases) and error.count == 12_345
    assert str(error) == f"{path}: axes: the axes give 12345 cases, more than the limit of 10000"


@pytest.mark.parametrize("options", [{}, {"max_cases": 10_000}, {"max_cases": 10**13}])
def test_more_cases_than_any_study_may_have_are_refused_whatever_the_caller_allows(tmp_path,
                                                                                   options):
    """A plain SpecError, not a TooManyCases: no confirmation makes it runnable."""
    error = _refused(_study(tmp_path, _max_time_axis(10**12)), **options)
    assert not isinstance(error, TooManyCases)
    assert error.problems == [("axes", "the axes give 1.0e+12 cases, more than the limit of "
                                       f"{MAX_CASES} cases a study may have")]


def test_the_count_is_the_product_of_the_axes_and_the_named_cases(tmp_path):
    axes = [{"field": f, "linspace": {"start": 1.0, "stop": 2.0, "num": 100}}
            for f in ("control.max_time", "regions.flyer.density", "regions.target.density")]
    assert _refused(_study(tmp_path, axes), max_cases=10).count == 10**6
    cases = [{"name": "a"}, {"name": "b"}, {"name": "c"}]
    axes = [{"field": "control.max_time", "values": [1e-6, 2e-6]}]
    assert _refused(_study(tmp_path, axes, cases=cases), max_cases=5).count == 6
    assert len(load_study(tmp_path / "study.yaml", max_cases=6).cases) == 6


def test_too_many_cases_pickles_with_its_count():
    error = pickle.loads(pickle.dumps(TooManyCases(10**12, 10_000, "s.yaml")))
    assert (error.count, error.limit, error.source) == (10**12, 10_000, "s.yaml")
    assert error.problems == [("axes", "the axes give 1.0e+12 cases, more than the limit of 10000")]


def test_a_range_wider_than_a_float_is_refused(tmp_path):
    path = _study(tmp_path, [{"field": "control.max_time",
                              "linspace": {"start": -1e308, "stop": 1e308, "num": 3}}])
    assert "stop - start is not a finite number" in str(_refused(path))


def test_a_list_another_field_made_is_a_spec_error_of_the_case(tmp_path):
    cases = [{"name": "a", "set": {"regions.flyer.velocity": []}}]
    path = _study(tmp_path, [{"field": "regions.flyer.velocity.0", "values": [1e5]}], cases=cases)
    assert ("regions.flyer.velocity.0", "case case=a, regions.flyer.velocity.0=100000.0: cannot "
            "be set: regions.flyer.velocity is a list of 0 items, which has no item 0"
            ) in _refused(path).problems


@pytest.mark.parametrize("field", ["regions.flyer.velocity.\u00b2", "regions.flyer.velocity.--1",
                                   "regions.flyer.velocity." + "9" * 5000])
def test_field_paths_with_odd_digits_are_spec_errors(tmp_path, field):
    path = _study(tmp_path, [{"field": field, "values": [1e5]}])
    assert "is not an index of regions.flyer.velocity" in str(_refused(path))


@pytest.mark.parametrize("value, reason", [("!!set {pressure: null}", "set is not a spec value"),
                                           ("!!binary aGVsbG8=", "bytes is not a spec value"),
                                           ("2020-01-01", "date is not a spec value"),
                                           ("{1: 2}", "a key must be a string, not int")])
def test_study_values_must_be_what_json_holds(tmp_path, value, reason):
    """Cases go to workers and into datasets as JSON."""
    path = tmp_path / "study.yaml"
    path.write_text(f"base: {PLANAR}\naxes:\n  - field: title\n    values: [x, {value}]\n")
    assert any(p.startswith("axes.0.values.1") and reason in r for p, r in _refused(path).problems)


def test_a_base_file_must_hold_what_json_holds(tmp_path):
    """A title of bytes is a valid run spec (pydantic decodes it), not a valid base."""
    base = tmp_path / "base.yaml"
    base.write_text(PLANAR.read_text().replace("title: planar impact Al on Al, 1 km/s, hydro",
                                               "title: !!binary aGVsbG8="))
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({"base": "base.yaml",
                                    "axes": [{"field": "control.max_time", "values": [1e-6]}]}))
    assert _refused(path).problems == [("base: " + str(base) + ": title",
                                        "bytes is not a spec value (use a string, number, "
                                        "list or mapping)")]


@pytest.mark.parametrize("base, reason", [("/dev/zero", "is not a regular file"),
                                          ("planar\x00.yaml", "not a usable file name"),
                                          ("missing.yaml", "file not found")])
def test_a_base_that_is_no_run_spec_file_is_an_error_of_the_study(tmp_path, base, reason):
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({"base": base, "axes": [{"field": "title", "values": ["x"]}]}))
    (problem,) = _refused(path).problems
    assert problem[0] == "base" and reason in problem[1]
