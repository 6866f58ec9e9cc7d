"""Speed and memory of the solver on the seed scene's physics, with medians of repeats.

For each particle count (about 3k, 30k, 300k by default) and thread count (1 and 2) it
runs the seed scene (iron cone on iron cylinder struck by an aluminium plate; strength,
two groups, partial disconnect 0.5), the same scene with the gradient correction, and the
same particles as a fluid without groups, for a fixed number of steps from the start
(or with ``--until T`` up to the simulated time T), each repeat in a fresh process with
the scenes alternating, and prints medians over the repeats of
particle-steps/s, pair evaluations/s, mean neighbours, seconds per step by phase
(neighbour search, pair loop, point-wise update, output) and peak memory per particle,
then the ratios the performance targets are stated in; once, the compile time on an
empty numba cache and the start-up time after it. Not part of the test suite.

``--scenes`` picks the scenes measured (by default the three above: ``solid``,
``corrected``, ``fluid``). The scene ``solid3d`` is the 3D seed scene,
``studies/seed_partial_3d.yaml`` (rod on the cone's flank; strength, two groups, partial
disconnect 0.5, about 100 neighbours) at the same particle counts, so that
``--scenes solid solid3d --sizes 100000 1000000 --threads 1 2`` measures the 2D and 3D
seed scenes side by side. With both in the table it then prints, for each size and thread
count, the 3D pair evaluations/s per core over the 2D figure (target 0.75 or more: within
25 %); with solid3d rows, also the 3D cost per particle-step at the largest size over that
at the smallest, per thread count (the cost ratio, target at most 1.3), and the 3D bytes
per particle at each size (target at most 1536). Figures are printed, not asserted.
Each worker first runs one step of the same scene kind at a small size (300 particles in
2D, 3000 in 3D, where 300 leave the rod without a particle), so that the kernels it needs
are compiled before the clock starts; a large size runs few steps (at least 3).

A fixed number of steps covers a different physical interval at each size: the time
step scales with the spacing, so 1000 steps of the 3k seed scene reach 18.6 us (the
plate has struck the cone: the cone moves from 4.5 us) and 100 steps at 30k 0.55 us
(the plate still in flight). ``--until 1e-5`` makes every size cover the plate's flight
and the first 5 us of the impact, the same physics, which is what a comparison of
sizes needs.

``--baseline DIR`` (a checkout of another commit, e.g. a clone of an earlier main) runs
that checkout's workers in the same alternation, on the same scenes, and prints its
rows (``base``) and the pair phase's time there over here. Before the table, this
machine's limits (``limits.py``: memory bandwidth, peak scalar and SIMD flop rates);
after each thread count, the seed scene's pair phase as a fraction of each, from flops
and bytes per pair counted from the code (both trees' codes).

Usage: ``python benchmarks/bench.py [--sizes 3000 30000 300000] [--threads 1 2]
[--repeats 3] [--scenes solid corrected fluid solid3d] [--until T] [--baseline DIR]
[--json FILE]``;
the JSON has every row of this tree (with ``size``, the count asked for, and ``n``, the
particles built), the limits and the ratios printed.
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
SEED_3D = ROOT / "studies" / "seed_partial_3d.yaml"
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


#: The scenes a row is measured for by default: the seed scene, with the gradient
#: correction, fluid.
SCENES = ("solid", "corrected", "fluid")
#: Every scene ``--scenes`` may name: those and the 3D seed scene (partial 0.5).
ALL_SCENES = (*SCENES, "solid3d")
LABELS = {"solid": "solid+disconn", "corrected": "  + correction", "fluid": "fluid, no grp",
          "solid3d": "3D solid+disc"}
#: Particles of the worker's warm-up scene: at 300 (or 1000) the 3D rod gets no particle.
WARMUP = {"solid3d": 3000}
#: Targets of the 3D issue: 3D pair evaluations/s per core over the 2D figure at least
#: this (within 25 %), cost per particle-step largest/smallest size at most this, bytes
#: per particle at most this.
TARGET_3D_2D, TARGET_COST, TARGET_BYTES = 0.75, 1.3, 1536


def scene_spec(n: int, scene: str):
    """The seed scene at ``n`` particles (partial 0.5), with the gradient correction, or
    its particles as a fluid; for ``solid3d`` the 3D seed scene (partial 0.5)."""
    import sphstudy

    if scene not in ALL_SCENES:
        raise ValueError(f"unknown scene {scene!r}; one of {', '.join(ALL_SCENES)}")
    path = SEED_3D if scene == "solid3d" else SEED
    data = sphstudy.load_spec(path).model_dump(by_alias=True, exclude_none=True)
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


def worker(n: int, threads: int, steps: int, repeats: int, scene: str,
           until: float = 0.0) -> dict:
    """Runs in its own process: the measurements of one scene at one thread count, over
    ``steps`` steps, or with ``until`` up to that simulated time from the start."""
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

    # load every compiled kernel first, on a small scene of the same kind (3D for solid3d)
    _, tiny = simulation(scene_spec(WARMUP.get(scene, 300), scene))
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
        taken = 0
        start = time.perf_counter()
        while sim.state.t < until if until else taken < steps:
            sim.step()
            taken += 1
            t0 = time.perf_counter()
            recorders.sample(sim, t0 - start, force=False)
            out += time.perf_counter() - t0
            pairs += float(sim.state.nn.sum())
        wall = time.perf_counter() - start
        phases = dict(sim.timers)
        phases["output"] = out
        phases["update"] = wall - out - sum(phases.get(p, 0.0) for p in
                                            ("neighbours", "pairs", "pointwise"))
        runs.append({"wall": wall, "pairs": pairs, "phases": phases, "steps": taken})
    results.close()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    npart = len(sim.state.m)
    med = lambda f: float(np.median([f(r) for r in runs]))  # noqa: E731
    return {
        "size": n, "n": npart, "dimension": spec.dimension, "threads": threads,
        "scene": scene, "steps": med(lambda r: r["steps"]), "until": until,
        "repeats": repeats,
        "particle_steps_per_s": med(lambda r: npart * r["steps"] / r["wall"]),
        "pairs_per_s": med(lambda r: r["pairs"] / r["wall"]),
        "mean_neighbours": med(lambda r: r["pairs"] / (npart * r["steps"])),
        "s_per_step": med(lambda r: r["wall"] / r["steps"]),
        "phases_s_per_step": {p: med(lambda r: r["phases"].get(p, 0.0) / r["steps"])
                              for p in PHASES},
        "peak_rss_mb": rss / 1024, "rss_before_scene_mb": rss0 / 1024,  # after compiling
        "bytes_per_particle": (rss - rss0) * 1024 / npart,
    }


def _run_worker(n, threads, steps, repeats, scene, tree=ROOT, until=0.0) -> dict:
    """One worker process, of this tree or of another checkout ``tree`` (its own code and
    its own bench.py, which must take the same ``--worker`` arguments: ``until`` is passed
    only when given)."""
    cmd = [sys.executable, str(tree / "benchmarks" / "bench.py"), "--worker", str(n),
           str(threads), str(steps), str(repeats), scene] + ([str(until)] if until else [])
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tree, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def startup(cache_dir: str) -> float:
    """Seconds from a fresh interpreter's first statement to the end of the first step of
    a tiny run (its result file written: one step), as ``sphstudy run`` makes it."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    code = ("import sys; sys.path.insert(0, 'tests'); "  # the tests' tiny spec
            "import time; t = time.perf_counter(); import os, tempfile, sphstudy; "
            "from tiny_specs import tiny_spec; "
            "from sphstudy.runner.loop import run_to_file; "
            "s = sphstudy.parse_spec(tiny_spec()); "
            "s = s.model_copy(update={'control': s.control.model_copy(update={'max_steps': 1})}); "
            "d = tempfile.TemporaryDirectory(); run_to_file(s, os.path.join(d.name, 'r.nc')); "
            "print(time.perf_counter() - t); d.cleanup()")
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


def _print_ratios(results: list[dict], args) -> dict:
    """The ratios the performance targets are stated in, from the table's rows (rows are
    matched by the particle count asked for, ``size``: the scenes build slightly different
    counts). Returns them for the JSON output."""
    def row(size, threads, scene="solid"):
        return next((r for r in results if r["size"] == size and r["threads"] == threads
                     and r["scene"] == scene), None)

    def cost(a, b):  # cost per particle-step in row b over that in row a
        return a["particle_steps_per_s"] / b["particle_steps_per_s"]

    ratios = {"cost_2d": [], "threads_2_over_1": [], "pairs_per_core_3d_over_2d": [],
              "cost_3d": [], "bytes_per_particle_3d": []}
    sizes = sorted({r["size"] for r in results})
    for a, b in itertools.pairwise(sizes):
        for threads in args.threads:
            ra, rb = row(a, threads), row(b, threads)
            if ra and rb:
                ratios["cost_2d"].append({"sizes": [a, b], "threads": threads,
                                          "ratio": cost(ra, rb)})
                print(f"cost per particle-step at {rb['n']} / at {ra['n']}, {threads} "
                      f"thread(s), solid: {cost(ra, rb):.2f}")
    if 1 in args.threads and 2 in args.threads:
        for scene in ("solid", "solid3d"):
            for size in sizes:
                r1, r2 = row(size, 1, scene), row(size, 2, scene)
                if r1 and r2:
                    ratio = r2["particle_steps_per_s"] / r1["particle_steps_per_s"]
                    ratios["threads_2_over_1"].append({"scene": scene, "size": size,
                                                       "ratio": ratio})
                    print(f"2 threads / 1 thread at {r1['n']}, {scene}: {ratio:.2f}")
    # the 3D issue's figures: 3D against 2D at the same size and threads, and 3D alone
    for threads in args.threads:
        for size in sizes:
            r2d, r3d = row(size, threads), row(size, threads, "solid3d")
            if r2d and r3d:
                per2, per3 = r2d["pairs_per_s"] / threads, r3d["pairs_per_s"] / threads
                ratios["pairs_per_core_3d_over_2d"].append(
                    {"size": size, "threads": threads, "pairs_per_s_per_core_2d": per2,
                     "pairs_per_s_per_core_3d": per3, "ratio": per3 / per2})
                print(f"3D/2D pair evaluations per second per core at {size} asked "
                      f"({r3d['n']} 3D, {r2d['n']} 2D particles), {threads} thread(s): "
                      f"{per3:.3g} / {per2:.3g} = {per3 / per2:.2f} "
                      f"(target {TARGET_3D_2D} or more)")
    sizes3d = sorted({r["size"] for r in results if r["scene"] == "solid3d"})
    if len(sizes3d) > 1:
        a, b = sizes3d[0], sizes3d[-1]
        for threads in args.threads:
            ra, rb = row(a, threads, "solid3d"), row(b, threads, "solid3d")
            if ra and rb:
                ratios["cost_3d"].append({"sizes": [a, b], "threads": threads,
                                          "ratio": cost(ra, rb)})
                print(f"cost ratio, cost per particle-step at {rb['n']} / at {ra['n']}, "
                      f"{threads} thread(s), solid3d: {cost(ra, rb):.2f} "
                      f"(target at most {TARGET_COST})")
    for size in sizes3d:
        for threads in args.threads:
            r = row(size, threads, "solid3d")
            if r:
                ratios["bytes_per_particle_3d"].append(
                    {"size": size, "threads": threads, "bytes": r["bytes_per_particle"]})
                print(f"bytes per particle at {r['n']}, {threads} thread(s), solid3d: "
                      f"{r['bytes_per_particle']:.0f} (target at most {TARGET_BYTES})")
    return ratios


def steps_for(n: int) -> int:
    return max(3, int(round(3.0e6 / n)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3000, 30000, 300000])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenes", nargs="+", choices=ALL_SCENES, default=list(SCENES),
                        help="Scenes measured, alternating (default: %(default)s); "
                             "solid3d is the 3D seed scene.")
    parser.add_argument("--json", type=Path, default=None, help="Also write the figures here.")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="Another checkout (e.g. a clone of an earlier main) whose workers "
                             "alternate with this tree's on the same scenes.")
    parser.add_argument("--until", type=float, default=0.0,
                        help="Run every size from the start to this simulated time (s) "
                             "instead of a fixed number of steps, so that sizes compare "
                             "the same physical interval.")
    parser.add_argument("--worker", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        n, threads, steps, repeats, scene, *until = args.worker
        print(json.dumps(worker(int(n), int(threads), int(steps), int(repeats), scene,
                                float(until[0]) if until else 0.0)))
        return
    print(machine())
    with tempfile.TemporaryDirectory() as cache:
        cold = startup(cache)
        warm = startup(cache)
    print(f"start-up to the first step: {cold:.1f} s on an empty numba cache (compiling), "
          f"{warm:.2f} s after it")
    probe = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "limits.py")],
                           capture_output=True, text=True, check=True)
    machine_limits = json.loads(probe.stdout.splitlines()[-1])
    print("limits: " + ", ".join(f"{k} {v:.3g}" for k, v in machine_limits.items()))
    trees = {"": ROOT} if args.baseline is None else {"": ROOT, "base ": args.baseline.resolve()}
    results = []
    header = (f"{'particles':>9} {'thr':>3} {'scene':>19} {'p-steps/s':>10} {'pairs/s':>9} "
              f"{'nn':>5} {'s/step':>8} " + " ".join(f"{p:>10}" for p in PHASES)
              + f" {'B/particle':>10}")
    print(header)
    for n in args.sizes:
        for threads in args.threads:
            # the scenes (and trees) alternate, a fresh process each time, so that a slow
            # spell of a shared machine falls on all; the figures are medians
            scenes = list(dict.fromkeys(args.scenes))
            runs = {(tag, scene): [] for tag in trees for scene in scenes}
            for _ in range(args.repeats):
                for scene in scenes:
                    for tag, tree in trees.items():
                        runs[tag, scene].append(
                            _run_worker(n, threads, steps_for(n), 1, scene, tree,
                                        args.until))
            row = {}
            for (tag, scene), measured in runs.items():
                r = row[tag, scene] = _median_run(measured)
                r["tree"] = "baseline" if tag else "this"
                if not tag:
                    results.append(r)
                phases = " ".join(f"{r['phases_s_per_step'][p]:10.2e}" for p in PHASES)
                print(f"{r['n']:9d} {threads:3d} {tag + LABELS[scene]:>19} "
                      f"{r['particle_steps_per_s']:10.3g} {r['pairs_per_s']:9.3g} "
                      f"{r['mean_neighbours']:5.1f} {r['s_per_step']:8.2e} {phases} "
                      f"{r['bytes_per_particle']:10.0f}", flush=True)
            for scene in ("corrected", "fluid"):
                if ("", scene) not in row or ("", "solid") not in row:
                    continue
                print(f"{'':9} {threads:3d} {scene} per particle-step "
                      f"{row['', scene]['s_per_step'] / row['', 'solid']['s_per_step']:.3f} "
                      f"of solid (processes alternating, medians of {args.repeats})", flush=True)
            _print_limits(row, threads, machine_limits, args.baseline is not None)
    ratios = _print_ratios(results, args)
    if args.json:
        args.json.write_text(json.dumps({"machine": machine(), "startup_cold_s": cold,
                                         "startup_warm_s": warm, "limits": machine_limits,
                                         "scenes": args.scenes, "runs": results,
                                         "ratios": ratios}, indent=1))


def _print_limits(row, threads, machine_limits, baseline):
    """The seed scene's pair pass (2D, and 3D when measured) against this machine's limits
    (``limits.py``), and with a baseline, this tree's pair phase over the baseline's."""
    import limits

    for tag, scene, flops, nbytes, unique in (
            ("", "solid", limits.PAIR_FLOPS, limits.PAIR_BYTES, 0.5),
            ("", "solid3d", limits.PAIR_FLOPS_3D, limits.PAIR_BYTES_3D, 0.5),
            ("base ", "solid", limits.GATHER_FLOPS, limits.GATHER_BYTES, 1.0)):
        r = row.get((tag, scene))
        if r is None:
            continue
        pairs = unique * r["pairs_per_s"] * r["s_per_step"] / r["phases_s_per_step"]["pairs"]
        f = limits.pair_fractions(machine_limits, pairs, threads, flops, nbytes)
        label = "3D " if scene == "solid3d" else ""
        print(f"{'':9} {threads:3d} {tag}{label}pair phase: {pairs:.3g} pairs computed/s, "
              f"{f['gflops']:.2f} GFLOP/s = {f['of_scalar_peak']:.1%} of scalar peak, "
              f"{f['of_simd_peak']:.1%} of SIMD peak; {f['of_bandwidth']:.1%} of memory "
              "bandwidth (upper bound)", flush=True)
    if baseline and ("base ", "solid") in row and ("", "solid") in row:
        a, b = row["base ", "solid"], row["", "solid"]
        print(f"{'':9} {threads:3d} pair phase, baseline / this tree: "
              f"{a['phases_s_per_step']['pairs'] / b['phases_s_per_step']['pairs']:.2f}; "
              f"per step {a['s_per_step'] / b['s_per_step']:.2f}", flush=True)


if __name__ == "__main__":
    main()
