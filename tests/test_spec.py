"""Tests of the run spec models, their error paths, YAML loading and the JSON Schema."""

from __future__ import annotations

import copy
import json
import math
import pickle
import time
from typing import Any

import pydantic
import pytest
import yaml

from sphstudy.spec.errors import SpecError, SpecProblems, from_validation_error
from sphstudy.spec.loading import (MAX_ALIAS_NODES, MAX_DEPTH, MAX_SPEC_BYTES, dump_spec, load_spec,
                                   load_yaml, parse_spec)
from sphstudy.schema import SCHEMA_MODELS, render_schemas, schemas, write_schemas
from sphstudy.spec import MAX_GROUPS, MAX_PARTICLES, RunSpec
from tiny_specs import drop, put

SEED_YAML = """\
title: disconnect factor seed scene (no disconnects)
units: cgs
dimension: 2
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e5, s: 1.55, gamma0: 2.10, gamma1: 0.0, solid_density: 2.7, pmin: -6.0e9}
    fe: {model: linear_us_up, c0: 5.958e5, s: 1.5175, gamma0: 2.035, gamma1: 0.0, solid_density: 7.85, pmin: -10.0e9}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.65e11, yield: 2.75e9}
    fe_armco: {model: elastic_perfectly_plastic, shear_modulus: 8.0e11, yield: 6.0e9}
regions:
  projectile:
    shape: {type: cylinder, radius: 0.1, length: 0.75}
    density: 2.7
    velocity: [0.0, 1.0e5, 0.0]
    eos: al
    strength: al_6061_t6
    transforms: [{rotate: [0, 0, 90]}, {translate: [0, 0.25, 0]}, {translate: [0, 1.5, 0]}, {translate: [1.5, 0, 0]}]
  cylinder:
    shape: {type: cylinder, radius: 1.0, length: 5.0}
    density: 7.85
    eos: fe
    strength: fe_armco
    transforms: [{translate: [0, -2.5, 0]}]
  cone:
    shape: {type: cone, radius: 1.0, length: 3.0}
    density: 7.85
    eos: fe
    strength: fe_armco
    transforms: [{translate: [0, 1.5, 0]}]
groups: {cylinder: [cylinder], cone: [cone]}
particles: {nparticles: 3000}
smoothing: {h_inp: 1.5, h_vary: true, average_nn: 40}
control: {max_time: 2.0e-4}
output:
  history: {interval: 0}
  probes: [{name: interface, kind: lagrangian, position: [0, 0, 0], variables: [yield, shear_modulus, sigma_th, sqrt_J2]}]
  snapshots: {interval: 2.0e-5, variables: [csq, nn_per_point, J1, sqrt_J2, maxps, eps_equiv, epsdot_equiv, yield, shear_modulus, stressd]}
  restart: {interval: 5.0e-7}
"""

SEED = yaml.safe_load(SEED_YAML)

ONE_D = {
    "dimension": 1,
    "units": "si",
    "materials": {"eos": {"cu": {"model": "linear_us_up", "c0": 3940.0, "s": 1.49,
                                 "gamma0": 2.0, "solid_density": 8930.0}}},
    "regions": {
        "flyer": {"shape": {"type": "box", "lower": [-0.01], "upper": [0.0]},
                  "density": 8930.0, "velocity": [500.0], "eos": "cu"},
        "target": {"shape": {"type": "box", "lower": [0.0], "upper": [0.02]},
                   "density": 8930.0, "eos": "cu"},
    },
    "particles": {"spacing": 1.0e-4},
    "control": {"max_time": 2.0e-6},
    "output": {"probes": [{"name": "mid", "position": [0.01], "variables": ["pressure"]}]},
}


def seed() -> dict[str, Any]:
    return copy.deepcopy(SEED)


def problems_of(data: Any) -> dict[str, str]:
    with pytest.raises(SpecError) as info:
        parse_spec(data, "case.yaml")
    assert info.value.source == "case.yaml"
    found: dict[str, str] = {}
    for path, reason in info.value.problems:  # one path may have several reasons
        found[path] = f"{found[path]}\n{reason}" if path in found else reason
    return found


# --- valid specs -------------------------------------------------------------


def test_seed_scene_is_valid():
    spec = parse_spec(seed())
    assert spec.dimension == 2
    assert list(spec.regions) == ["projectile", "cylinder", "cone"]  # particle order
    assert spec.materials.strength["fe_armco"].yield_ == 6.0e9
    assert spec.regions["cylinder"].velocity == [0.0, 0.0, 0.0]
    assert spec.regions["projectile"].transforms[0].rotate == [0.0, 0.0, 90.0]
    assert spec.regions["projectile"].transforms[0].translate is None
    assert spec.groups == {"cylinder": ["cylinder"], "cone": ["cone"]}
    assert spec.coupling.disconnect_objects is False
    assert spec.control.cfl == 0.3 and spec.smoothing.average_nn == 40
    assert spec.has_strength()


def test_one_d_box_spec_pads_vectors_and_uses_defaults():
    spec = parse_spec(copy.deepcopy(ONE_D))
    assert spec.units == "si" and spec.dimension == 1
    assert spec.regions["flyer"].velocity == [500.0, 0.0, 0.0]
    assert spec.output.probes[0].position == [0.01, 0.0, 0.0]
    assert spec.regions["target"].strength is None and not spec.has_strength()
    assert spec.materials.eos["cu"].pmin == 0.0 and spec.materials.eos["cu"].gamma1 == 0.0
    assert spec.particles.nparticles is None and spec.particles.spacing == 1.0e-4
    assert spec.output.snapshots.interval is None and spec.output.restart.interval is None


def test_yield_may_be_given_by_field_name_and_is_written_by_alias():
    data = put(seed(), "materials.strength.fe_armco", {
        "model": "elastic_perfectly_plastic", "shear_modulus": 8.0e11, "yield_": 6.0e9})
    spec = parse_spec(data)
    assert spec.materials.strength["fe_armco"].yield_ == 6.0e9
    as_json = json.loads(spec.to_json())
    assert as_json["materials"]["strength"]["fe_armco"]["yield"] == 6.0e9
    assert "yield_" not in spec.to_json()


def test_pyyaml_exponent_without_dot_is_still_a_number():
    # PyYAML (YAML 1.1) reads 2e-4, and even 2.75e9 (no exponent sign), as strings;
    # the spec still takes them as numbers, and still refuses non-finite ones.
    assert SEED["materials"]["strength"]["al_6061_t6"]["yield"] == "2.75e9"
    assert parse_spec(seed()).materials.strength["al_6061_t6"].yield_ == 2.75e9
    assert "finite number" in problems_of(put(seed(), "materials.eos.al.c0", "1e400"))["materials.eos.al.c0"]
    spec = parse_spec(yaml.safe_load(SEED_YAML.replace("max_time: 2.0e-4", "max_time: 2e-4")))
    assert spec.control.max_time == 2e-4


def test_higher_priority_and_translated_regions_are_accepted():
    data = put(seed(), "regions.cone.priority", 2)
    put(data, "regions.cone.transforms", [{"translate": [0, 1.5]}, {"rotate": [0, 0, -30]}])
    spec = parse_spec(data)
    assert spec.regions["cone"].priority == 2
    assert spec.regions["cone"].transforms[0].translate == [0.0, 1.5, 0.0]


# --- malformed specs: (what is wrong, how, path, reason) ---------------------


def _both_particle_counts(d):
    return put(d, "particles.spacing", 0.01)


def _region_in_two_groups(d):
    return put(d, "groups.both", ["cylinder", "cone"])


def _box_1d(d, lower, upper):
    return put(d, "regions.target.shape", {"type": "box", "lower": lower, "upper": upper})


MALFORMED = [
    ("dimension 4", lambda d: put(d, "dimension", 4),
     "dimension", "dimension must be 1, 2 or 3, not 4"),
    ("dimension 0", lambda d: put(d, "dimension", 0), "dimension", "dimension must be 1, 2 or 3"),
    ("dimension boolean", lambda d: put(d, "dimension", True), "dimension", "not a boolean"),
    ("axisymmetric geometry in 3D", lambda d: put(put(d, "geometry", "axisymmetric"), "dimension", 3),
     "geometry", "axisymmetric geometry needs dimension 2 (r-z), not 3"),
    ("unknown geometry", lambda d: put(d, "geometry", "spherical"),
     "geometry", "'cartesian' or 'axisymmetric'"),
    ("the old cylindrical key", lambda d: put(d, "cylindrical", False),
     "cylindrical", "Extra inputs are not permitted"),
    ("unknown top-level key", lambda d: put(d, "titel", "x"), "titel", "Extra inputs are not permitted"),
    ("bad units", lambda d: put(d, "units", "imperial"), "units", "'cgs' or 'si'"),
    ("missing control", lambda d: drop(d, "control"), "control", "Field required"),
    ("missing max_time", lambda d: put(d, "control", {"cfl": 0.3}), "control.max_time", "Field required"),
    ("negative density", lambda d: put(d, "regions.projectile.density", -2.7),
     "regions.projectile.density", "greater than 0"),
    ("zero radius in region named like its shape",
     lambda d: put(d, "regions.cylinder.shape.radius", 0.0),
     "regions.cylinder.shape.radius", "greater than 0"),
    ("unknown shape key", lambda d: put(d, "regions.cone.shape.height", 3.0),
     "regions.cone.shape.height", "Extra inputs are not permitted"),
    ("unknown shape type", lambda d: put(d, "regions.cone.shape.type", "pyramid"),
     "regions.cone.shape", "'pyramid'"),
    ("infinite c0", lambda d: put(d, "materials.eos.al.c0", math.inf),
     "materials.eos.al.c0", "finite number"),
    ("nan velocity", lambda d: put(d, "regions.projectile.velocity.1", math.nan),
     "regions.projectile.velocity.1", "finite number"),
    ("positive pmin", lambda d: put(d, "materials.eos.fe.pmin", 1.0e9),
     "materials.eos.fe.pmin", "less than or equal to 0"),
    ("negative s", lambda d: put(d, "materials.eos.fe.s", -1.0), "materials.eos.fe.s", "greater than or equal to 0"),
    ("negative yield", lambda d: put(d, "materials.strength.fe_armco.yield", -1.0),
     "materials.strength.fe_armco.yield", "greater than or equal to 0"),
    ("yield as a boolean", lambda d: put(d, "materials.strength.fe_armco.yield", True),
     "materials.strength.fe_armco.yield", "not a boolean"),
    ("unknown eos model", lambda d: put(d, "materials.eos.al.model", "tillotson"),
     "materials.eos.al", "'tillotson'"),
    ("no eos at all", lambda d: put(d, "materials.eos", {}), "materials.eos", "at least 1"),
    ("no regions", lambda d: put(d, "regions", {}), "regions", "at least 1"),
    ("unknown eos name", lambda d: put(d, "regions.cone.eos", "steel"),
     "regions.cone.eos", "unknown eos 'steel' (known: 'al', 'fe')"),
    ("unknown strength name", lambda d: put(d, "regions.cone.strength", "steel"),
     "regions.cone.strength", "unknown strength model 'steel' (known: 'al_6061_t6', 'fe_armco')"),
    ("bad region name", lambda d: put(d, "regions.2nd", d["regions"]["cone"]),
     "regions.2nd", "'2nd' is not a valid name"),
    ("region name with a newline", lambda d: put(d, "regions.cone\n", d["regions"]["cone"]),
     "regions.cone\n", "not a valid name"),
    ("bad group name", lambda d: put(d, "groups.my group", ["cone"]),
     "groups.my group", "not a valid name"),
    ("unknown group member", lambda d: put(d, "groups.cone", ["cone", "dome"]),
     "groups.cone.1", "unknown region 'dome' (known: 'projectile', 'cylinder', 'cone')"),
    ("region in two groups", _region_in_two_groups,
     "groups.both", "region 'cylinder' is already in group 'cylinder'"),
    ("empty group", lambda d: put(d, "groups.cone", []), "groups.cone", "at least 1"),
    ("z velocity in 2D", lambda d: put(d, "regions.projectile.velocity", [0, 1e5, 3.0]),
     "regions.projectile.velocity.2", "z component must be 0 in 2D"),
    ("z translation in 2D", lambda d: put(d, "regions.cone.transforms.0.translate", [0, 1.5, 1]),
     "regions.cone.transforms.0.translate.2", "z component must be 0 in 2D"),
    ("z probe position in 2D", lambda d: put(d, "output.probes.0.position", [0, 0, 1]),
     "output.probes.0.position.2", "z component must be 0 in 2D"),
    ("rotation about x in 2D", lambda d: put(d, "regions.projectile.transforms.0.rotate", [90]),
     "regions.projectile.transforms.0.rotate", "only rotation about z"),
    ("too many components", lambda d: put(d, "regions.projectile.velocity", [0, 1, 0, 0]),
     "regions.projectile.velocity", "at most 3 items"),
    ("transform with both steps", lambda d: put(d, "regions.cone.transforms.0.rotate", [0, 0, 10]),
     "regions.cone.transforms.0", "give exactly one of rotate or translate"),
    ("empty transform", lambda d: put(d, "regions.cone.transforms.0", {}),
     "regions.cone.transforms.0", "give exactly one of rotate or translate"),
    ("unknown transform", lambda d: put(d, "regions.cone.transforms.0", {"scale": [2]}),
     "regions.cone.transforms.0.scale", "Extra inputs are not permitted"),
    ("both nparticles and spacing", _both_particle_counts,
     "particles", "give exactly one of nparticles or spacing"),
    ("neither nparticles nor spacing", lambda d: put(d, "particles", {}),
     "particles", "give exactly one of nparticles or spacing"),
    ("too many particles", lambda d: put(d, "particles.nparticles", 3 * 10**8),
     "particles.nparticles", "cannot fit in memory"),
    ("fractional particle count", lambda d: put(d, "particles.nparticles", 3000.5),
     "particles.nparticles", "valid integer"),
    ("average_nn with fixed h", lambda d: put(d, "smoothing.h_vary", False),
     "smoothing.average_nn", "needs h_vary to be true"),
    ("cfl above 1", lambda d: put(d, "control.cfl", 1.5), "control.cfl", "less than or equal to 1"),
    ("negative history interval", lambda d: put(d, "output.history.interval", -1.0),
     "output.history.interval", "greater than or equal to 0"),
    ("unknown output variable", lambda d: put(d, "output.probes.0.variables.1", "temperature"),
     "output.probes.0.variables.1", "Input should be 'csq'"),
    ("repeated output variable", lambda d: put(d, "output.snapshots.variables.2", "csq"),
     "output.snapshots.variables.2", "'csq' is listed twice"),
    ("probe without variables", lambda d: put(d, "output.probes.0.variables", []),
     "output.probes.0.variables", "at least 1"),
    ("duplicate probe name", lambda d: d["output"]["probes"].append(d["output"]["probes"][0]) or d,
     "output.probes.1.name", "duplicate probe name 'interface'"),
    ("probe name not an identifier", lambda d: put(d, "output.probes.0.name", "at interface"),
     "output.probes.0.name", "not a valid name"),
    ("damage without failure model", lambda d: put(d, "output.snapshots.variables.0", "damage"),
     "output.snapshots.variables.0", "'damage' needs a failure model"),
    ("factor without disconnect_objects",
     lambda d: put(d, "coupling.factors", [{"groups": ["cone", "cylinder"], "factor": 0.5}]),
     "coupling.factors", "factors given but disconnect_objects is false"),
    ("factor between one group", lambda d: put(d, "coupling.factors", [{"groups": ["cone", "cone"], "factor": 0.5}]),
     "coupling.factors.0.groups", "the two groups must differ"),
    ("factor with three groups",
     lambda d: put(d, "coupling.factors", [{"groups": ["cone", "cylinder", "x"], "factor": 0.5}]),
     "coupling.factors.0.groups", "at most 2 items"),
    ("infinite factor", lambda d: put(d, "coupling.factors", [{"groups": ["cone", "cylinder"], "factor": math.inf}]),
     "coupling.factors.0.factor", "finite number"),
    ("mode and disconnect_objects together",
     lambda d: put(put(d, "coupling.mode", "disconnected"), "coupling.disconnect_objects", True),
     "coupling.disconnect_objects", "already sets the group coupling"),
    ("partial without factor", lambda d: put(d, "coupling.mode", "partial"),
     "coupling.factor", "mode 'partial' needs a factor"),
    ("factor without a mode", lambda d: put(d, "coupling", {"factor": 0.5}),
     "coupling.factor", "a factor needs mode 'partial'"),
    ("disconnects with one group", lambda d: put(put(d, "groups", {"cone": ["cone"]}),
                                                 "coupling.mode", "disconnected"),
     "coupling", "need at least two groups"),
    ("damage disconnects without failure", lambda d: put(d, "coupling.disconnect_damage", True),
     "coupling.disconnect_damage", "need a failure model"),
    ("unknown mode", lambda d: put(d, "coupling.mode", "glued"),
     "coupling.mode", "'welded', 'disconnected' or 'partial'"),
    ("bad tension criterion", lambda d: put(d, "coupling.tension", "shear"),
     "coupling.tension", "'normal_stress', 'pressure' or 'separation'"),
]


@pytest.mark.parametrize(
    "mutate, path, reason", [case[1:] for case in MALFORMED], ids=[case[0] for case in MALFORMED]
)
def test_malformed_seed_specs(mutate, path, reason):
    problems = problems_of(mutate(seed()))
    assert path in problems, problems
    assert reason in problems[path]


def test_no_two_malformed_cases_are_the_same():
    assert len({case[0] for case in MALFORMED}) == len(MALFORMED) >= 14


MALFORMED_1D = [
    ("cylinder in 1D", lambda d: put(d, "regions.target.shape", {"type": "cylinder", "radius": 1, "length": 1}),
     "regions.target.shape.type", "a cylinder needs dimension 2 or 3; in 1D use a box"),
    ("ring in 1D", lambda d: put(d, "regions.target.shape",
                                 {"type": "ring", "inner_radius": 1, "outer_radius": 2}),
     "regions.target.shape.type", "a ring needs dimension 2 (an annulus in the x-y plane); in 1D use a box"),
    ("y velocity in 1D", lambda d: put(d, "regions.flyer.velocity", [500, 1]),
     "regions.flyer.velocity.1", "y component must be 0 in 1D"),
    ("rotation in 1D", lambda d: put(d, "regions.flyer.transforms", [{"rotate": [0, 0, 180]}]),
     "regions.flyer.transforms.0.rotate", "rotation is not allowed in 1D"),
    ("2D box in 1D", lambda d: _box_1d(d, [0, 0], [1, 1]),
     "regions.target.shape.lower", "a box needs 1 components per corner in 1D, got 2"),
    ("box upper below lower", lambda d: _box_1d(d, [0.0], [-1.0]),
     "regions.target.shape.upper.0", "upper x (-1) must be greater than lower x (0)"),
    ("box corners of different lengths", lambda d: _box_1d(d, [0.0], [1.0, 1.0]),
     "regions.target.shape.upper", "has 2 components but lower has 1"),
    ("strength variable without strength", lambda d: put(d, "output.probes.0.variables", ["pressure", "sqrt_J2"]),
     "output.probes.0.variables.1", "'sqrt_J2' needs a region with strength"),
]


@pytest.mark.parametrize(
    "mutate, path, reason", [case[1:] for case in MALFORMED_1D], ids=[case[0] for case in MALFORMED_1D]
)
def test_malformed_one_d_specs(mutate, path, reason):
    problems = problems_of(mutate(copy.deepcopy(ONE_D)))
    assert path in problems, problems
    assert reason in problems[path]


def three_d() -> dict[str, Any]:
    """The seed scene in 3D: its cylinders and cone are solids of revolution about y."""
    return put(seed(), "dimension", 3)


def test_three_d_spec_keeps_rotations_and_vectors():
    data = put(three_d(), "regions.projectile.velocity", [0.0, 1.0e5, 2.0e4])
    put(data, "regions.projectile.transforms.0.rotate", [30, 45, 90])
    put(data, "regions.cone.transforms.0.translate", [0, 1.5, 0.25])
    put(data, "output.probes.0.position", [0, 0, 0.5])
    put(data, "regions.plate", {"shape": {"type": "box", "lower": [-1, 5, -1], "upper": [1, 6, 1]},
                                "density": 7.85, "eos": "fe"})
    spec = parse_spec(data)
    assert spec.dimension == 3 and spec.geometry == "cartesian"
    assert spec.regions["projectile"].velocity == [0.0, 1.0e5, 2.0e4]
    assert spec.regions["projectile"].transforms[0].rotate == [30.0, 45.0, 90.0]
    assert spec.regions["cone"].transforms[0].translate == [0.0, 1.5, 0.25]
    assert spec.output.probes[0].position == [0.0, 0.0, 0.5]
    assert spec.regions["plate"].shape.upper == [1.0, 6.0, 1.0]
    assert parse_spec(seed()).geometry == "cartesian"  # the default


MALFORMED_3D = [
    ("ring in 3D", lambda d: put(d, "regions.cone.shape",
                                 {"type": "ring", "inner_radius": 0.5, "outer_radius": 1.0}),
     "regions.cone.shape.type", "a ring needs dimension 2 (an annulus in the x-y plane); in 3D use "
     "a cylinder, cone, sphere or box"),
    ("2D box in 3D", lambda d: put(d, "regions.cone.shape", {"type": "box", "lower": [0, 0], "upper": [1, 1]}),
     "regions.cone.shape.lower", "a box needs 3 components per corner in 3D, got 2"),
    ("box of 4 components", lambda d: put(d, "regions.cone.shape",
                                          {"type": "box", "lower": [0, 0, 0, 0], "upper": [1, 1, 1, 1]}),
     "regions.cone.shape.lower", "at most 3 items"),
]


@pytest.mark.parametrize(
    "mutate, path, reason", [case[1:] for case in MALFORMED_3D], ids=[case[0] for case in MALFORMED_3D]
)
def test_malformed_three_d_specs(mutate, path, reason):
    problems = problems_of(mutate(three_d()))
    assert path in problems, problems
    assert reason in problems[path]


def test_whole_spec_problems_are_reported_together():
    data = put(seed(), "regions.cone.eos", "steel")
    put(data, "groups.cone", ["dome"])
    put(data, "regions.projectile.velocity.2", 1.0)
    put(data, "coupling.disconnect_objects", True)
    put(data, "coupling.factors", [{"groups": ["cone", "cylinder"], "factor": 0.5},
                                   {"groups": ["cylinder", "cone"], "factor": 0.2},
                                   {"groups": ["cone", "nose"], "factor": 1.5}])
    problems = problems_of(data)
    assert set(problems) == {
        "regions.cone.eos", "groups.cone.0", "regions.projectile.velocity.2",
        "coupling.factors.1.groups", "coupling.factors.2.groups.1",
    }
    assert "already have a factor" in problems["coupling.factors.1.groups"]
    assert "unknown group 'nose' (known: 'cylinder', 'cone')" in problems["coupling.factors.2.groups.1"]


def test_strength_variables_need_strength_in_the_seed_scene_too():
    data = seed()
    for region in data["regions"].values():
        del region["strength"]
    problems = problems_of(data)
    assert "'yield' needs a region with strength" in problems["output.probes.0.variables.0"]
    assert "output.probes.0.variables.2" not in problems  # sigma_th is not strength-only
    assert "'stressd' needs a region with strength" in problems["output.snapshots.variables.9"]


def test_top_level_must_be_a_mapping():
    assert "got a list" in problems_of([1, 2])[""]
    assert "the file is empty" in problems_of(None)[""]


# --- errors --------------------------------------------------------------------


def test_spec_error_lines():
    err = SpecError([("regions.a.density", "must be > 0"), ("", "file not found")], "x.yaml")
    assert str(err) == "x.yaml: regions.a.density: must be > 0\nx.yaml: file not found"
    assert str(SpecError([("dimension", "bad")])) == "dimension: bad"
    assert err.problems[0] == ("regions.a.density", "must be > 0")


def test_from_validation_error_strips_prefix_tags_and_expands_problems():
    data = put(seed(), "regions.cylinder.shape.radius", -1.0)
    put(data, "regions.cylinder.shape.cylinder", 1.0)  # an extra key named like the tag
    with pytest.raises(pydantic.ValidationError) as info:
        RunSpec.model_validate(data)
    err = from_validation_error(info.value, "s.yaml", data)
    assert dict(err.problems) == {
        "regions.cylinder.shape.radius": "Input should be greater than 0",
        "regions.cylinder.shape.cylinder": "Extra inputs are not permitted",
    }
    # Without the input the tag pydantic inserts is kept.
    raw = from_validation_error(info.value, "s.yaml")
    assert "regions.cylinder.shape.cylinder.radius" in dict(raw.problems)

    data = put(seed(), "output.probes.0.variables.3", "yield")
    with pytest.raises(pydantic.ValidationError) as info:
        RunSpec.model_validate(data)
    assert dict(from_validation_error(info.value).problems) == {
        "output.probes.0.variables.3": "'yield' is listed twice"
    }


def test_errors_pickle():
    err = pickle.loads(pickle.dumps(SpecError([("dimension", "bad")], "x.yaml")))
    assert err.problems == [("dimension", "bad")] and err.source == "x.yaml"
    assert pickle.loads(pickle.dumps(SpecProblems([(("a", 0), "bad")]))).problems == [(("a", 0), "bad")]


def test_spec_problems_message_is_readable_in_plain_pydantic_errors():
    assert str(SpecProblems([(("a", 0), "bad"), ((), "worse")])) == "a.0: bad; worse"
    with pytest.raises(pydantic.ValidationError, match="unknown eos 'steel'"):
        RunSpec.model_validate(put(seed(), "regions.cone.eos", "steel"))


# --- loading -------------------------------------------------------------------


def test_load_spec_reads_yaml(tmp_path):
    path = tmp_path / "seed.yaml"
    path.write_text(SEED_YAML)
    assert load_spec(path) == parse_spec(seed())


def test_load_spec_names_the_file_in_field_errors(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(SEED_YAML.replace("    density: 2.7\n", "    density: -2.7\n"))
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert str(info.value) == f"{path}: regions.projectile.density: Input should be greater than 0"


def test_load_spec_missing_file(tmp_path):
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path / "nope.yaml")
    assert info.value.source.endswith("nope.yaml")
    assert str(info.value).endswith("nope.yaml: file not found")


def test_load_spec_directory(tmp_path):
    with pytest.raises(SpecError, match="is a directory"):
        load_spec(tmp_path)


def test_load_spec_yaml_syntax_error_gives_line_and_column(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("dimension: 2\nregions:\n  a: {shape: [1, 2}\n")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    (problem,) = info.value.problems
    assert problem[0] == ""
    assert "invalid YAML at line 3, column" in problem[1]
    assert str(info.value).startswith(f"{path}: invalid YAML at line 3")


def test_aliases_count_to_the_nesting_depth_at_exactly_its_limit():
    """An alias adds its anchor's depth where it stands: a chain of aliases reaching
    `MAX_DEPTH` levels (the top mapping, then one list a link) loads; one more is refused."""
    def chain(levels):
        return "a0: &a0 [1]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n"
                                         for i in range(1, levels - 1))

    assert load_yaml(chain(MAX_DEPTH), "s.yaml")["a0"] == [1]
    assert "nesting deeper than" in _yaml_problem(chain(MAX_DEPTH + 1))


@pytest.mark.parametrize("text, reason", [
    ("", "the file is empty"),
    ("- 1\n- 2\n", "got a list"),
    ("just text\n", "got a string"),
])
def test_load_spec_top_level_not_a_mapping(tmp_path, text, reason):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(SpecError, match=reason) as info:
        load_spec(path)
    assert info.value.source == str(path)


def test_load_spec_not_utf8(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"title: \xff\xfe\n")
    with pytest.raises(SpecError, match="not UTF-8"):
        load_spec(path)


def test_dump_spec_round_trips_the_full_spec():
    spec = parse_spec(seed())
    text = dump_spec(spec)
    data = yaml.safe_load(text)
    assert parse_spec(data) == spec
    assert list(data) == list(RunSpec.model_fields)  # full spec, field order kept
    assert data["control"]["cfl"] == 0.3  # defaults included
    assert data["materials"]["strength"]["fe_armco"]["yield"] == 6.0e9
    assert data["regions"]["projectile"]["transforms"][1] == {"translate": [0.0, 0.25, 0.0]}
    assert list(data["regions"]) == ["projectile", "cylinder", "cone"]
    one_d = parse_spec(copy.deepcopy(ONE_D))
    assert parse_spec(yaml.safe_load(dump_spec(one_d))) == one_d


def test_to_json_is_valid_json_of_the_full_spec():
    spec = parse_spec(seed())
    assert RunSpec.model_validate_json(spec.to_json()) == spec


# --- schema --------------------------------------------------------------------


def _walk(node: Any):
    if isinstance(node, dict):
        yield node
        for value in node.values():
            yield from _walk(value)
    elif isinstance(node, list):
        for value in node:
            yield from _walk(value)


def test_schemas_cover_the_run_spec():
    all_schemas = schemas()
    assert set(all_schemas) == set(SCHEMA_MODELS) == {"run_spec.schema.json",
                                                      "study_spec.schema.json",
                                                      "fit_spec.schema.json"}
    run = all_schemas["run_spec.schema.json"]
    assert run == RunSpec.model_json_schema()
    assert run["additionalProperties"] is False
    assert set(run["required"]) == {"dimension", "materials", "regions", "particles", "control"}
    region_shape = run["$defs"]["Region"]["properties"]["shape"]
    assert set(region_shape["discriminator"]["mapping"]) == {"cylinder", "cone", "box", "sphere",
                                                             "ring", "layer"}
    assert "yield" in run["$defs"]["ElasticPerfectlyPlastic"]["properties"]
    assert run["properties"]["regions"]["additionalProperties"] is False
    assert run["$defs"]["Probe"]["properties"]["variables"]["uniqueItems"] is True
    assert run["$defs"]["Probe"]["properties"]["variables"]["minItems"] == 1


def test_every_field_in_the_schema_has_a_description():
    run = schemas()["run_spec.schema.json"]
    models = [run, *run["$defs"].values()]
    for model in models:
        assert model.get("description"), model.get("title")
        assert model.get("additionalProperties") is False, model.get("title")
        for name, prop in model["properties"].items():
            assert prop.get("description"), f"{model['title']}.{name}"


def test_schema_uses_only_json_schema_keywords_for_bounds():
    text = json.dumps(schemas())
    for node in _walk(json.loads(text)):
        assert not {"gt", "ge", "lt", "le"} & set(node), node
    assert '"exclusiveMinimum": 0' in text


def test_write_schemas(tmp_path):
    target = tmp_path / "out" / "schemas"
    paths = write_schemas(target)
    assert [p.name for p in paths] == ["run_spec.schema.json", "study_spec.schema.json",
                                       "fit_spec.schema.json"]
    for path in paths:
        text = path.read_text()
        assert text.endswith("}\n")
        assert text == json.dumps(json.loads(text), indent=2, sort_keys=True) + "\n"
        assert render_schemas()[path.name] == text


def test_max_particles_is_exposed_for_the_geometry_builder():
    assert MAX_PARTICLES == 200_000_000
    assert parse_spec(put(seed(), "particles.nparticles", MAX_PARTICLES)).particles.nparticles == MAX_PARTICLES


# --- the fuzzed boundary (issue 13; tests/test_fuzz_specs.py) ---------------------


def _yaml_problem(text: str) -> str:
    """The one problem `load_yaml` finds in `text`, within the 2 s any input may take."""
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_yaml(text, "s.yaml")
    assert time.perf_counter() - start < 2.0
    (problem,) = info.value.problems
    assert problem[0] == "" and info.value.source == "s.yaml"
    return problem[1]


def test_an_unknown_eos_beside_a_verification_block_is_the_error_reported():
    data = put(put(copy.deepcopy(ONE_D), "verification", {"reference": "planar_impact"}),
               "regions.target.eos", "steel")
    assert problems_of(data) == {"regions.target.eos": "unknown eos 'steel' (known: 'cu')"}
    parse_spec(put(data, "regions.target.eos", "cu"))  # and with it known, the spec is valid


@pytest.mark.parametrize("character, shown", [("\x00", "#x0000"), ("\x07", "#x0007"),
                                              ("\x1b", "#x001b"), ("\x7f", "#x007f"),
                                              ("\ufffe", "#xfffe")])
def test_control_characters_are_spec_errors_at_their_line_and_column(tmp_path, character, shown):
    path = tmp_path / "s.yaml"
    path.write_text(f"dimension: 1\ntitle: a{character}b\n", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert str(info.value) == (f"{path}: invalid YAML at line 2, column 9: character {shown} "
                               "is not allowed (special characters are not allowed)")


def test_invalid_utf8_is_a_spec_error_at_its_byte_line_and_column(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"dimension: 1\ntitle: \xff\xfe\n")
    with pytest.raises(SpecError, match=r"not UTF-8 text \(invalid start byte at byte 20, "
                                        r"line 2, column 8\)"):
        load_spec(path)


@pytest.mark.parametrize("text", [
    "a: " + "[" * 5000 + "]" * 5000,
    "a: " + "[" * 100_000 + "]" * 100_000,
    "a: " + "{b: " * 5000 + "1" + "}" * 5000,
    "".join("  " * i + f"k{i}:\n" for i in range(5000)),
    "a:\n " + "- " * 5000 + "1\n",
], ids=["flow lists 5000", "flow lists 100000", "flow mappings 5000", "block mappings 5000",
        "block lists 5000"])
def test_deep_nesting_is_refused_quickly_at_its_line_and_column(text):
    problem = _yaml_problem(text)
    assert problem.startswith("invalid YAML at line ")
    assert f"nesting deeper than {MAX_DEPTH} levels of mappings and lists" in problem


def test_nesting_of_64_levels_is_read():
    assert load_yaml("[" * (MAX_DEPTH - 1) + "1" + "]" * (MAX_DEPTH - 1))  # the top level is one


@pytest.mark.parametrize("text, reason", [
    ("a0: &a0 [1]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 100)),
     "nesting deeper than 64"),
    ("a0: &a0 {x: 1}\n" + "".join(f"a{i}: &a{i} {{<<: *a{i - 1}, y{i}: 1}}\n"
                                   for i in range(1, 2000)), "nesting deeper than 64"),
    ("a: &a [1, *a]\n", "alias *a lies inside the collection it names"),
    ("a: &a {b: *a}\n", "alias *a lies inside the collection it names"),
    ("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n" for i in range(1, 9)),
     f"more than the limit of {MAX_ALIAS_NODES}"),
], ids=["alias chain", "merge chain", "recursive list", "recursive mapping", "billion laughs"])
def test_aliases_may_not_nest_deeper_recurse_or_explode(text, reason):
    assert reason in _yaml_problem(text)


@pytest.mark.parametrize("text, reason", [
    ("a: !!bool maybe\n", "invalid YAML value 'maybe' for !!bool"),
    ("a: !!int ''\n", "invalid YAML value '' for !!int"),
    ("a: !!float ''\n", "invalid YAML value '' for !!float"),
    ("a: !!timestamp x\n", "invalid YAML value 'x' for !!timestamp"),
    ("a: 0x" + "f" * 300 + "\n", "integer beyond the range of a float"),
    ("a: " + "1" * 400 + "\n", "integer beyond the range of a float"),
    ("a: 1" + "0" * 5000 + "\n", "for !!int (Exceeds the limit (4300 digits)"),
])
def test_scalars_their_tag_does_not_fit_are_spec_errors_at_their_line(text, reason):
    problem = _yaml_problem(text)
    assert problem.startswith("invalid YAML at line 1, column 4: ") and reason in problem


@pytest.mark.parametrize("name, reason", [
    ("/dev/zero", "is not a regular file"),
    ("spec\x00.yaml", "not a usable file name"),
    ("\ud800.yaml", "not a usable file name"),
])
def test_paths_that_are_not_spec_files_are_spec_errors(tmp_path, name, reason):
    with pytest.raises(SpecError, match=reason):
        load_spec(tmp_path / name)


def test_a_file_larger_than_a_spec_is_not_read(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("# " + "x" * MAX_SPEC_BYTES + "\n")
    with pytest.raises(SpecError, match=f"larger than {MAX_SPEC_BYTES} bytes"):
        load_spec(path)


@pytest.mark.parametrize("path, value", [("regions.target.priority", 2**63),
                                         ("particles.seed", 2**64),
                                         ("control.max_steps", 10**300)])
def test_spec_integers_fit_in_64_bits(path, value):
    assert "less than or equal to 9223372036854775807" in problems_of(
        put(copy.deepcopy(ONE_D), path, value))[path]


def test_groups_are_at_most_max_groups():
    """The coupling table a study hashes has MAX_GROUPS^2 weights at most (2000 groups:
    3 s to hash)."""
    data = copy.deepcopy(ONE_D)
    box = data["regions"].pop("target")
    for k in range(MAX_GROUPS + 1):
        data["regions"][f"r{k}"] = put(copy.deepcopy(box), "shape.lower", [0.02 * (k + 1)])
        put(data["regions"][f"r{k}"], "shape.upper", [0.02 * (k + 2)])
    data["groups"] = {f"g{k}": [f"r{k}"] for k in range(MAX_GROUPS + 1)}
    assert "at most 100 items" in problems_of(data)["groups"]
    del data["groups"]["g0"]
    parse_spec(data)


def test_the_schema_gives_the_particle_count_its_maximum():
    nparticles = RunSpec.model_json_schema()["$defs"]["Particles"]["properties"]["nparticles"]
    assert nparticles["anyOf"][0]["maximum"] == MAX_PARTICLES
