"""States and rates for checking the pair pass against a reference (``test_pair_pass.py``).

Each case is a studies/ spec, coarsened or changed to reach one branch of the pair loops,
run to ``UNTIL`` (its time, past the first contact, into tension and damage); its state then and the rates one
evaluation of it gives are kept in ``tests/data/pair_rates.npz``. That file was written by
``python tests/pair_reference.py`` with the gather-form pair pass (each pair computed from
both sides), before the pass computed each pair once. ``planar_rz`` was re-recorded
(``python tests/pair_reference.py planar_rz``) when the axisymmetric pair terms took the
pair radius (docs/choices.md, "Axisymmetric runs"): since then it guards the half-pair
pass's axisymmetric terms against change, not against the gather form.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = HERE / "data" / "pair_rates.npz"
#: How long each case runs before its state is kept (s; a case not named: ``STEPS`` steps).
UNTIL = {"seed_partial": 1.5e-5, "seed_failure_f2": 1.5e-5, "seed_failure_every": 1.5e-5,
         "seed_sum": 1.5e-5, "rings_corrected": 1.0e-5, "seed_partial_3d": 1.2e-5}
STEPS = 30
#: The rates an evaluation writes (fields of ``solver.State``).
RATES = ("dv", "drho", "de", "dS", "grad", "nn", "mumax", "stats", "p", "rho")
#: The state's fields an evaluation writes without reading them (not kept; the sound
#: speed is, for the time step of ``Simulation.resume``).
WRITTEN = ("dv", "drho", "de", "dS", "grad", "nn", "mumax", "stats", "p")


def cases() -> dict:
    """Case name: the spec mapping (paths relative to studies/)."""
    from sphstudy.spec.loading import load_yaml, read_text
    from tiny_specs import put

    def study(name, **changes):
        path = REPO / "studies" / f"{name}.yaml"
        spec = load_yaml(read_text(path, "YAML"), str(path))
        for field, value in changes.items():
            spec = put(spec, field.replace("__", "."), value)
        return spec

    return {
        # strength, two groups at partial 0.5 (normal-stress tension test), steered h
        "seed_partial": study("seed_partial", particles={"nparticles": 1500}),
        # pmin failure, damage disconnects, a weight outside [0, 1] (stress_only split)
        "seed_failure_f2": study("seed_failure", particles={"nparticles": 1500},
                                 coupling__factor=2.0),
        # a weight above 1 on every term, the pressure tension test
        "seed_failure_every": study("seed_failure", particles={"nparticles": 1500},
                                    coupling__factor=-1.0, coupling__weighting="every_term",
                                    coupling__tension="pressure"),
        # density by summation (the kernel sum's weights), the separation tension test
        "seed_sum": study("seed_partial", particles={"nparticles": 1500},
                          density_method="sum_mW", coupling__tension="separation"),
        # artificial stress and the gradient correction, elastic
        "rings_corrected": study("stability/rings", particles={"spacing": 0.002},
                                 gradient_correction=True),
        # a fluid (no deviator), 1D
        "planar_al_al": study("planar_al_al"),
        # axisymmetric, strength: the hoop sums and the mirror images
        "planar_rz": study("planar_al_fe_strength_rz", particles={"spacing": 0.02}),
        # 3D: strength, groups, partial
        "seed_partial_3d": study("seed_partial_3d", particles={"nparticles": 3000},
                                 smoothing={"h_inp": 1.5, "h_vary": True, "average_nn": 60}),
    }


def simulation(spec_data: dict, state=None, until=None):
    """The case's simulation, on ``state`` (a ``State``'s dict) when given, else run to
    ``until`` (or STEPS steps)."""
    import sphstudy
    from solver import Simulation, State
    from sphstudy.runner.scene import build_scene

    scene = build_scene(sphstudy.parse_spec(spec_data))
    sim = Simulation(scene.state, scene.table, scene.numerics, scene.coupling)
    if state is None:
        sim.initialise()
        while sim.state.t < until if until else sim.state.step < STEPS:
            sim.step()
        assert sim.status is None, sim.status
    else:  # copies: an evaluation writes in place; the fields not kept as a new scene's
        sim.resume(State.from_dict({**scene.state.to_dict(),
                                    **{k: np.array(v) for k, v in state.items()}}))
    return sim


def rates(sim) -> dict:
    """The rates of one evaluation of the simulation's state."""
    sim.evaluate()
    return {name: getattr(sim.state, name).copy() for name in RATES}


def main(names: list[str]) -> None:
    """Record the named cases (all when none is named), keeping the others' records."""
    sys.path.insert(0, str(HERE))
    every = cases()
    arrays = dict(np.load(DATA)) if names and DATA.exists() else {}
    for name in names or every:
        spec = every[name]
        sim = simulation(spec, until=UNTIL.get(name))
        s = sim.state
        print(name, f"t {s.t:.3g}, damaged {int((s.damage >= 1).sum()) if s.damage.size else 0}, "
              f"cross pairs in tension {int(s.stats[..., 1].sum()) if s.stats.size else 0}")
        for key, value in sim.state.to_dict().items():
            if key not in WRITTEN:
                arrays[f"{name}/state/{key}"] = np.array(value)  # a copy: evaluate writes in place
        for key, value in rates(sim).items():
            arrays[f"{name}/rates/{key}"] = value
    np.savez_compressed(DATA, **arrays)
    print(f"{DATA.relative_to(REPO)}: {DATA.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main(sys.argv[1:])
