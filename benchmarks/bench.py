"""Speed and memory of the solver on the seed scene's physics, with medians of repeats.

For each particle count (about 3k, 30k, 300k by default) and thread count (1 and 2) it
runs the seed scene (iron cone on iron cylinder struck by an aluminium plate; strength,
two groups, partial disconnect 0.5), the same scene with the gradient correction, and the
same particles as a fluid without groups, for a fixed number of steps from the start
(the plate entering contact), each repeat in a fresh process with the scenes
alternating, and prints medians over the repeats of
particle-steps/s, pair evaluations/s, mean neighbours, seconds per step by phase
(neighbour search, pair loop, point-wise update, output) and peak memory per particle,
then the ratios the performance targets are stated in; once, the compile time on an
empty numba cache and the start-up time after it. Not part of the test suite.

Usage: ``python benchmarks/bench.py [--sizes 3000 30000 300000] [--threads 1 2]
[--repeats 3] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "studies" / "seed_scene.yaml"
PHASES = ("neighbours", "pairs", "pointwise", "update", "output")


def machine() -> str:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return (f"{model or platform.processor()}, {os.cpu_count()} CPUs, {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, numpy {np.__version__}, "
            f"numba {numba.__version__}")


#: The scenes a row is measured for: the seed scene, with the gradient correction, fluid.
SCENES = ("solid", "corrected", "fluid")
LABELS = {"solid": "solid+disconn", "corrected": "  + correction", "fluid": "fluid, no grp"}


def scene_spec(n: int, scene: str):
    """The seed scene at ``n`` particles (partial 0.5), with the gradient correction, or
    its particles as a fluid."""
    import sphstudy

    data = sphstudy.load_spec(SEED).model_dump(by_alias=True, exclude_none=True)
    data["particles"] = {"nparticles": n}
    data["output"] = {"history": {"interval": data["control"]["max_time"] / 2000}}
    data["gradient_correction"] = scene == "corrected"
    if scene == "fluid":
        data["groups"] = {}
        data["coupling"] = {}
        data["materials"]["strength"] = {}
        for region in data["regions"].values():
            region.pop("strength", None)
    else:
        data["coupling"] = {"mode": "partial", "factor": 0.5}
    return sphstudy.parse_spec(data)


def worker(n: int, threads: int, steps: int, repeats: int, scene: str) -> dict:
    """Runs in its own process: the measurements of one scene at one thread count."""
    import numba

    from solver import Simulation
    from sphstudy.runner.output import ResultFile
    from sphstudy.runner.recorders import Recorders
    from sphstudy.runner.scene import build_scene

    numba.set_num_threads(threads)

    def simulation(spec):
        scene = build_scene(spec)
        sim = Simulation(scene.state, scene.table, scene.numerics, scene.coupling)
        sim.initialise()
        return scene, sim

    _, tiny = simulation(scene_spec(300, scene))  # load every compiled kernel first
    tiny.step()
    del tiny
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    spec = scene_spec(n, scene)
    built, sim = simulation(spec)
    results = ResultFile.create(Path(tempfile.mkdtemp()) / "bench.nc", spec, built)
    recorders = Recorders(spec, built, results)  # its "output" phase includes the file writes
    sim.step()  # the first step outside the clock
    runs = []
    for _ in range(repeats):
        sim.timers = {}
        out = 0.0
        pairs = 0.0
        start = time.perf_counter()
        for _ in range(steps):
            sim.step()
            t0 = time.perf_counter()
            recorders.sample(sim, t0 - start, force=False)
            out += time.perf_counter() - t0
            pairs += float(sim.state.nn.sum())
        wall = time.perf_counter() - start
        phases = dict(sim.timers)
        phases["output"] = out
        phases["update"] = wall - out - sum(phases.get(p, 0.0) for p in
                                            ("neighbours", "pairs", "pointwise"))
        runs.append({"wall": wall, "pairs": pairs, "phases": phases})
    results.close()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    npart = len(sim.state.m)
    med = lambda f: float(np.median([f(r) for r in runs]))  # noqa: E731
    return {
        "n": npart, "threads": threads, "scene": scene, "steps": steps, "repeats": repeats,
        "particle_steps_per_s": med(lambda r: npart * steps / r["wall"]),
        "pairs_per_s": med(lambda r: r["pairs"] / r["wall"]),
        "mean_neighbours": med(lambda r: r["pairs"] / (npart * steps)),
        "s_per_step": med(lambda r: r["wall"] / steps),
        "phases_s_per_step": {p: med(lambda r: r["phases"].get(p, 0.0) / steps) for p in PHASES},
        "peak_rss_mb": rss / 1024, "rss_before_scene_mb": rss0 / 1024,  # after compiling
        "bytes_per_particle": (rss - rss0) * 1024 / npart,
    }


def _run_worker(n, threads, steps, repeats, scene, env=None) -> dict:
    cmd = [sys.executable, __file__, "--worker", str(n), str(threads), str(steps),
           str(repeats), scene]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def startup(cache_dir: str) -> float:
    """Seconds from a fresh interpreter to the end of the first step of a tiny run."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    code = ("import sys; sys.path.insert(0, 'tests'); "  # the tests' tiny spec
            "import time; t = time.perf_counter(); import sphstudy; "
            "from tiny_specs import tiny_spec; "
            "s = sphstudy.parse_spec(tiny_spec()); "
            "s = s.model_copy(update={'control': s.control.model_copy(update={'max_steps': 1})}); "
            "sphstudy.run(s); print(time.perf_counter() - t)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, cwd=ROOT, check=True)
    return float(done.stdout.split()[-1])


def _median_run(runs: list[dict]) -> dict:
    """Figure by figure, the median over runs of one scene made in separate processes."""
    out = dict(runs[0])
    for key in ("particle_steps_per_s", "pairs_per_s", "mean_neighbours", "s_per_step",
                "peak_rss_mb", "rss_before_scene_mb", "bytes_per_particle"):
        out[key] = float(np.median([r[key] for r in runs]))
    out["phases_s_per_step"] = {
        p: float(np.median([r["phases_s_per_step"][p] for r in runs])) for p in PHASES}
    out["repeats"] = len(runs)
    return out


def _print_ratios(results: list[dict], args) -> None:
    """The ratios the performance targets are stated in, from the table's rows."""
    def row(n, threads, scene="solid"):
        return next((r for r in results if r["n"] == n and r["threads"] == threads
                     and r["scene"] == scene), None)
    ns = sorted({r["n"] for r in results})
    for a, b in itertools.pairwise(ns):
        for threads in args.threads:
            ra, rb = row(a, threads), row(b, threads)
            print(f"cost per particle-step at {b} / at {a}, {threads} thread(s), solid: "
                  f"{ra['particle_steps_per_s'] / rb['particle_steps_per_s']:.2f}")
    if 1 in args.threads and 2 in args.threads:
        for n in ns:
            print(f"2 threads / 1 thread at {n}, solid: "
                  f"{row(n, 2)['particle_steps_per_s'] / row(n, 1)['particle_steps_per_s']:.2f}")


def steps_for(n: int) -> int:
    return max(3, int(round(3.0e6 / n)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3000, 30000, 300000])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None, help="Also write the figures here.")
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        n, threads, steps, repeats, scene = args.worker
        print(json.dumps(worker(int(n), int(threads), int(steps), int(repeats), scene)))
        return
    print(machine())
    with tempfile.TemporaryDirectory() as cache:
        cold = startup(cache)
        warm = startup(cache)
    print(f"start-up to the first step: {cold:.1f} s on an empty numba cache (compiling), "
          f"{warm:.2f} s after it")
    results = []
    header = (f"{'particles':>9} {'thr':>3} {'scene':>14} {'p-steps/s':>10} {'pairs/s':>9} "
              f"{'nn':>5} {'s/step':>8} " + " ".join(f"{p:>10}" for p in PHASES)
              + f" {'B/particle':>10}")
    print(header)
    for n in args.sizes:
        for threads in args.threads:
            # the scenes alternate, a fresh process each time, so that a slow spell of a
            # shared machine falls on all; the figures are medians over the processes
            runs = {scene: [] for scene in SCENES}
            for _ in range(args.repeats):
                for scene in SCENES:
                    runs[scene].append(_run_worker(n, threads, steps_for(n), 1, scene))
            row = {}
            for scene in SCENES:
                r = row[scene] = _median_run(runs[scene])
                results.append(r)
                phases = " ".join(f"{r['phases_s_per_step'][p]:10.2e}" for p in PHASES)
                print(f"{r['n']:9d} {threads:3d} {LABELS[scene]:>14} "
                      f"{r['particle_steps_per_s']:10.3g} {r['pairs_per_s']:9.3g} "
                      f"{r['mean_neighbours']:5.1f} {r['s_per_step']:8.2e} {phases} "
                      f"{r['bytes_per_particle']:10.0f}", flush=True)
            for scene in ("corrected", "fluid"):
                print(f"{'':9} {threads:3d} {scene} per particle-step "
                      f"{row[scene]['s_per_step'] / row['solid']['s_per_step']:.3f} of solid "
                      f"(processes alternating, medians of {args.repeats})", flush=True)
    _print_ratios(results, args)
    if args.json:
        args.json.write_text(json.dumps({"machine": machine(), "startup_cold_s": cold,
                                         "startup_warm_s": warm, "runs": results}, indent=1))


if __name__ == "__main__":
    main()
