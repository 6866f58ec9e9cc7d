"""The pair pass, which computes each neighbour pair once and adds its antisymmetric
contributions to both particles, gives the rates of the gather form (each pair computed
from both sides) to 1e-12, on states that reach every branch of the pair loops
(``pair_reference.py``); and it is deterministic for a given thread count. The
axisymmetric case's record was rewritten by the half-pair pass when the r-z pair terms
changed (the pair radius), so it holds those terms unchanged rather than against the
gather form."""

import numba
import numpy as np
import pytest

from pair_reference import DATA, RATES, cases, rates, simulation

REFERENCE = np.load(DATA)
CASES = cases()
#: Relative to the largest magnitude of each rate: the sums' order differs between the forms.
TOLERANCE = 1e-12


def _reference(name, kind):
    prefix = f"{name}/{kind}/"
    return {k[len(prefix):]: REFERENCE[k] for k in REFERENCE.files if k.startswith(prefix)}


#: The case whose record the half-pair pass wrote (see the module's docstring).
RECORDED_BY_THE_PASS = "planar_rz"


@pytest.mark.parametrize("name", [n for n in CASES if n != RECORDED_BY_THE_PASS])
def test_rates_agree_with_the_gather_form(name):
    _assert_rates_match_the_record(name)


def test_axisymmetric_rates_are_unchanged():
    _assert_rates_match_the_record(RECORDED_BY_THE_PASS)


def _assert_rates_match_the_record(name):
    got = rates(simulation(CASES[name], _reference(name, "state")))
    for key, want in _reference(name, "rates").items():
        have = got[key]
        assert have.shape == want.shape, key
        if want.dtype.kind in "iu":
            np.testing.assert_array_equal(have, want, err_msg=key)
        elif want.size:
            scale = np.abs(want).max()
            assert np.abs(have - want).max() <= TOLERANCE * scale, (key, np.abs(have - want).max(), scale)


@pytest.mark.parametrize("name", ["seed_partial", "planar_rz"])
def test_rates_are_deterministic_for_a_thread_count(name):
    state = _reference(name, "state")
    for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
        numba.set_num_threads(threads)
        try:
            first, second = (rates(simulation(CASES[name], state)) for _ in range(2))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        for key in RATES:
            np.testing.assert_array_equal(first[key], second[key], err_msg=f"{key}, {threads}")
