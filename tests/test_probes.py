"""Probes that mean something: one outside every body is refused, and an Eulerian probe
the material leaves records NaN with ``neighbours`` = 0 and a warning, never a stale value."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sphstudy.runner.scene import build_scene
from sphstudy.spec import SpecError
from sphstudy.spec.loading import parse_spec
from tiny_specs import tiny_spec


def _probe(kind, position, variables=("pressure",)):
    return {"output": {"probes": [{"name": "p", "kind": kind, "position": position,
                                   "variables": list(variables)}]}}


@pytest.mark.parametrize("kind", ["lagrangian", "eulerian"])
def test_a_probe_far_from_every_particle_is_refused_with_the_distance(kind):
    with pytest.raises(SpecError) as info:
        build_scene(parse_spec(tiny_spec(**_probe(kind, [1.0e9, 0.25]))))
    [(path, reason)] = info.value.problems
    assert path == "output.probes.0.position"
    # the nearest particle is the target's corner column at x = 0.475
    assert reason.startswith("is 1e+09 from the nearest particle, beyond the kernel support "
                             "2 h = 0.15")


def test_a_probe_just_inside_the_kernel_support_is_accepted():
    # 2 h = 0.15 beyond the flyer's last column at x = -0.475, level with a particle row
    scene = build_scene(parse_spec(tiny_spec(**_probe("eulerian", [-0.475 - 0.149, 0.225]))))
    assert len(scene.state.m) == 200
    with pytest.raises(SpecError, match="beyond the kernel support"):
        build_scene(parse_spec(tiny_spec(**_probe("eulerian", [-0.475 - 0.151, 0.225]))))


def test_an_eulerian_probe_the_material_leaves_records_nan_and_warns(tmp_path, spec_file, cli):
    # the flyer leaves at 2 km/s, away from the target: gone from the probe within 2 us
    data = tiny_spec(regions={"flyer": {"velocity": [-2.0e5, 0.0]}},
                     **_probe("eulerian", [-0.45, 0.225], ("pressure", "density")))
    data["output"]["snapshots"] = {}
    out = tmp_path / "out.nc"
    result = cli("run", spec_file(data), "-o", out, "-q")
    assert result.exit_code == 0, result.output
    assert "warning: " in result.output and "probe 'p': no particle reaches" in result.output
    with xr.open_datatree(out) as tree:
        probe = tree["probes/p"].ds.load()
        warnings = tree.attrs["warnings"]
    covered = probe["neighbours"].values > 0
    assert covered[0] and not covered[-1]
    first_lost = int(np.argmin(covered))
    assert covered[:first_lost].all() and not covered[first_lost:].any()  # it stays gone
    for name in ("pressure", "density"):
        values = probe[name].values
        assert np.isfinite(values[covered]).all()
        assert np.isnan(values[~covered]).all()  # no stale value, no zero
    assert probe["density"].values[0] > 2.0
    lost_at = float(probe["time"].values[first_lost])
    assert f"from t = {lost_at:.6g} on ({(~covered).sum()} records)" in warnings
