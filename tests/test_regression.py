"""Results unchanged: every run in studies/ against fingerprints recorded before the
restructuring of the package (``regression_cases.py``), exactly."""

import json

import pytest
from regression_cases import RECORD, fingerprint, runs

pytestmark = pytest.mark.slow


def test_every_run_in_studies_matches_its_recorded_fingerprint():
    recorded = json.loads(RECORD.read_text())
    computed = {}
    cache = {}
    for name, data in runs():
        key = json.dumps(data, sort_keys=True)
        if key not in cache:
            cache[key] = json.loads(json.dumps(fingerprint(data)))
        computed[name] = cache[key]
    assert sorted(computed) == sorted(recorded)
    differ = [name for name in recorded if computed[name] != recorded[name]]
    assert not differ, f"{len(differ)} runs changed, first: {differ[:3]}"
