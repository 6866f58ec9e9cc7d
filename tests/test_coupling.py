"""One coupling representation: every way of writing a coupling becomes one
``CouplingTable``, which is what a study hashes and what the solver reads."""

from typing import get_args

import numpy as np
import pytest
from tiny_specs import put, tiny_spec

from solver import TENSION_CODES
from sphstudy.runner.scene import build_scene
from sphstudy.spec import SpecError, parse_spec
from sphstudy.spec.coupling import Tension
from sphstudy.study import case_key

THREE_GROUPS = {"a": ["flyer"], "b": ["target"], "c": ["third"]}


def spec_with(coupling, groups=None):
    data = tiny_spec(coupling=coupling)
    if groups:
        data["regions"]["third"] = {"shape": {"type": "box", "lower": [0.5, 0.0],
                                              "upper": [1.0, 0.5]},
                                    "density": 2.7, "eos": "al", "strength": "al"}
        data["groups"] = groups
    return parse_spec(data)


@pytest.mark.parametrize("a, b", [
    ({"mode": "welded"}, {"mode": "partial", "factor": 0.0}),
    ({"mode": "welded"}, {"mode": "welded", "factor": 0.7}),
    ({"mode": "welded"}, {}),
    ({"mode": "disconnected"}, {"mode": "partial", "factor": 1.0}),
    ({"mode": "disconnected"}, {"disconnect_objects": True}),
    ({"mode": "partial", "factor": 0.5},
     {"disconnect_objects": True, "factors": [{"groups": ["target", "flyer"], "factor": 0.5}]}),
    ({"mode": "partial", "factor": -1.0},
     {"disconnect_objects": True, "factors": [{"groups": ["flyer", "target"], "factor": -1.0}]}),
])
def test_spellings_of_one_coupling_are_one_table_and_one_run(a, b):
    sa, sb = spec_with(a), spec_with(b)
    assert sa.coupling_table == sb.coupling_table
    assert sa.canonical_json() == sb.canonical_json() and case_key(sa) == case_key(sb)


def test_different_couplings_are_different_runs():
    keys = {case_key(spec_with(c)) for c in (
        {"mode": "welded"}, {"mode": "partial", "factor": 0.5}, {"mode": "disconnected"},
        {"mode": "partial", "factor": 0.5, "tension": "pressure"},
        {"mode": "disconnected", "disconnect_damage": True, "failure": "pmin"})}
    assert len(keys) == 5


def test_table_weights_per_group_pair():
    # SPHINX form: a pair without a factor is fully disconnected
    spec = spec_with({"disconnect_objects": True,
                      "factors": [{"groups": ["b", "a"], "factor": 0.25},
                                  {"groups": ["a", "c"], "factor": 2.0}]}, THREE_GROUPS)
    table = spec.coupling_table
    assert table.groups == ("a", "b", "c")
    np.testing.assert_array_equal(np.array(table.weights),
                                  [[1.0, 0.75, -1.0], [0.75, 1.0, 0.0], [-1.0, 0.0, 1.0]])
    assert table.disconnects
    assert not spec_with({"mode": "welded"}, THREE_GROUPS).coupling_table.disconnects


def test_the_scene_hands_the_table_to_the_solver_as_it_is():
    spec = spec_with({"mode": "partial", "factor": 0.3, "tension": "separation",
                      "disconnect_damage": True, "failure": "pmin"})
    coupling = build_scene(spec).coupling
    np.testing.assert_array_equal(coupling.weights, np.array(spec.coupling_table.weights))
    assert coupling.weights[0, 1] == 1.0 - 0.3  # the same double as the kernel computed before
    assert coupling.objects and coupling.cut_damaged and coupling.criterion == 2
    welded = build_scene(spec_with({"mode": "welded"})).coupling
    assert not welded.objects and not welded.cut_damaged


def test_a_factor_without_a_mode_is_refused():
    data = put(tiny_spec(), "coupling", {"factor": 0.5})
    with pytest.raises(SpecError, match="a factor needs mode 'partial'"):
        parse_spec(data)


def test_every_tension_criterion_has_a_solver_code():
    assert set(get_args(Tension)) == set(TENSION_CODES)
