"""What groups and disconnects cost per step, measured side by side in one process.

Runs the seed scene (studies/seed_scene.yaml, 3000 particles) for a fixed number of
steps in four variants — no groups, groups welded, partial 0.5, disconnected — a few
times each, interleaved, and prints the median seconds per step and the ratio to the
scene without groups. Usage: ``python benchmarks/coupling_cost.py [--steps N] [--repeats R]``.
"""

import argparse
import platform
import time
from pathlib import Path

import numpy as np

import sphstudy
from solver import Simulation
from sphstudy.runner.scene import build_scene

SEED = Path(__file__).resolve().parents[1] / "studies" / "seed_scene.yaml"


def variants():
    base = sphstudy.load_spec(SEED).model_dump(by_alias=True)
    out = {}
    for name, groups, coupling in [
        ("no groups", {}, {}),
        ("groups, welded", base["groups"], {"mode": "welded"}),
        ("partial 0.5", base["groups"], {"mode": "partial", "factor": 0.5}),
        ("disconnected", base["groups"], {"mode": "disconnected"}),
    ]:
        out[name] = sphstudy.parse_spec({**base, "groups": groups, "coupling": coupling})
    return out


def seconds_per_step(spec, steps):
    scene = build_scene(spec)
    sim = Simulation(scene.state, scene.table, scene.numerics, scene.coupling)
    sim.initialise()
    start = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return (time.perf_counter() - start) / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    specs = variants()
    for spec in specs.values():  # compile and warm up
        seconds_per_step(spec, 5)
    times = {name: [] for name in specs}
    for _ in range(args.repeats):
        for name, spec in specs.items():
            times[name].append(seconds_per_step(spec, args.steps))
    print(f"{platform.processor() or platform.machine()}, {platform.python_version()}, "
          f"{args.steps} steps x {args.repeats} repeats, seed scene")
    base = np.median(times["no groups"])
    for name, values in times.items():
        med = np.median(values)
        print(f"{name:16s} {1e3 * med:8.3f} ms/step   x{med / base:5.3f}")


if __name__ == "__main__":
    main()
