"""PySPH 1.0b2 and sphstudy side by side on the colliding rubber rings, evaluations counted.

PySPH's ``examples/solid_mech/rings.py`` (Gray, Monaghan & Swift 2001: E = 1e7 Pa,
nu = 0.3975, rings of radii 3 and 4 cm meeting at 0.059 c0 each, dx = 0.5 mm, h = 1.5 dx,
artificial stress epsilon 0.3, n 4, a fixed dt of 1e-8 s to tf = 5e-5 s; 17.6k particles)
against ``studies/stability/rings.yaml`` at the same spacing, h and end time (its own
CFL time step). PySPH is installed into its own virtual environment,
``benchmarks/.venv-pysph`` (never a dependency of sphstudy; the first time builds it,
about 3.5 minutes), and its example is copied and patched (numpy 2: ``pa.G[0]``,
``pa.E[0]``, ``pa.nu[0]`` in its one format string), not the package.

PySPH runs as the example is (its scheme's default integrator, EPEC) and with
``integrator_cls=PECIntegrator`` at each ``--pec-dt`` (the example's scheme otherwise
unchanged), through ``pysph_counted.py``, which counts the force evaluations the run
makes (calls of ``Integrator.compute_accelerations``) and reads those its integrator's
``one_timestep`` is written with, the neighbour loops (equation groups with sources) of
one evaluation, and whether the run stayed stable (finite velocities, kinetic energy not
above the initial: an elastic collision cannot gain any). sphstudy's evaluations are
counted the same way, by wrapping ``Simulation.evaluate`` in the run that fills the numba
cache; the timed run is the plain ``sphstudy run``.

Reported per thread count and configuration: integrator, dt, steps, evaluations (and per
step), particle evaluations per second (particles x evaluations / seconds of the time
loop: PySPH's own "Run took", sphstudy's run-loop clock) and time to solution (the wall
time of the whole command to tf, compiled code cached, start-up included); then
sphstudy's evaluations/s over PySPH's best, and its time to solution over PySPH's
default and over PySPH's fastest stable configuration.

Usage: ``python benchmarks/pysph_rings.py [--threads 1 2] [--pec-dt 1e-8 2e-8]``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench import machine  # this folder is the script's first import path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / "benchmarks" / ".venv-pysph"
RINGS = ROOT / "studies" / "stability" / "rings.yaml"
COUNTED = ROOT / "benchmarks" / "pysph_counted.py"
TF = 5.0e-5
PYSPH_DT = 1.0e-8


def pysph_python() -> Path:
    """The venv's interpreter, creating the venv and installing PySPH when missing."""
    python = VENV / "bin" / "python"
    if not python.exists():
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "pysph==1.0b2"], check=True)
        print(f"installed PySPH 1.0b2 into {VENV.relative_to(ROOT)} in "
              f"{time.perf_counter() - t:.0f} s")
    return python


def patched_example(python: Path, directory: Path) -> Path:
    """A copy of PySPH's rings example with the numpy-2 fix in its format string."""
    where = subprocess.run([str(python), "-c", "import pysph, os; print(os.path.dirname("
                            "pysph.__file__))"], capture_output=True, text=True, check=True)
    source = Path(where.stdout.strip()) / "examples" / "solid_mech" / "rings.py"
    text = source.read_text()
    fixed = text.replace("% (pa.G, pa.E, pa.nu))", "% (pa.G[0], pa.E[0], pa.nu[0]))")
    if fixed == text:
        raise RuntimeError(f"{source}: the format string to patch was not found")
    path = directory / "rings.py"
    path.write_text(fixed)
    return path


def _timed(cmd, env, cwd) -> tuple[float, str]:
    t = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=cwd, check=True, capture_output=True, text=True)
    return time.perf_counter() - t, done.stdout


def pysph(threads: int, work: Path, integrator: str, dt: float) -> dict:
    """One PySPH configuration, compiled first by a 10-step run, then timed to tf."""
    python = pysph_python()
    example = patched_example(python, work)
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
    mode = ["--openmp"] if threads > 1 else ["--no-openmp"]
    cmd = [str(python), str(COUNTED), str(example), integrator, *mode, "--disable-output",
           "-d", str(work / "out"), "--timestep", repr(dt)]
    _timed([*cmd, "--tf", repr(10 * dt)], env, work)  # generate and compile the code
    full, log = _timed([*cmd, "--tf", repr(TF)], env, work)
    counted = json.loads(log.splitlines()[-1])
    loop = float(re.search(r"Run took: ([0-9.eE+-]+) secs", log).group(1))
    stable = counted["finite"] and counted["kinetic_ratio"] <= 1.0 + 1e-3
    return {"code": "PySPH", **counted, "dt": dt, "loop_s": loop,
            "evaluations_per_s": counted["particles"] * counted["evaluations"] / loop,
            "time_to_solution_s": full,
            "classification": f"{'stable' if stable else 'unstable'} "
                              f"(KE {counted['kinetic_ratio']:.3f} of initial)"}


#: ``sphstudy run`` with ``Simulation.evaluate`` counted, in all and within ``initialise``
#: (before the run loop's clock starts); the argv follows on its command line.
COUNTING_CLI = """import json, sys
import solver.simulation as simulation
from sphstudy.cli import app
count = {"evaluations": 0, "in_initialise": 0}
evaluate, initialise = simulation.Simulation.evaluate, simulation.Simulation.initialise
def counted_evaluate(self):
    count["evaluations"] += 1
    evaluate(self)
def counted_initialise(self):
    before = count["evaluations"]
    initialise(self)
    count["in_initialise"] += count["evaluations"] - before
simulation.Simulation.evaluate = counted_evaluate
simulation.Simulation.initialise = counted_initialise
try:
    app(sys.argv[1:])
except SystemExit as done:
    assert not done.code, done.code
print(json.dumps(count))
"""


def sphstudy_run(threads: int, work: Path) -> dict:
    spec = work / "rings.yaml"
    text = RINGS.read_text().replace("particles: {spacing: 0.001}", "particles: {spacing: 0.0005}")
    text = text.replace("control: {max_time: 1.5e-4}", f"control: {{max_time: {TF}}}")
    spec.write_text(text)
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    out = work / "rings.nc"
    args = ["run", str(spec), "-o", str(out), "--overwrite", "--quiet"]
    _, log = _timed([sys.executable, "-c", COUNTING_CLI, *args], env, work)  # fills the cache
    count = json.loads(log.splitlines()[-1])
    evaluations = count["evaluations"] - count["in_initialise"]  # those the loop clock times
    counted_steps = _attrs(out)["steps"]
    full, _ = _timed([str(Path(sys.executable).with_name("sphstudy")), *args], env, work)
    a = _attrs(out)
    if int(a["steps"]) != int(counted_steps):
        raise RuntimeError(f"the counted run took {counted_steps} steps, the timed one {a['steps']}")
    n, loop = int(a["nparticles"]), float(a["wall_time"])
    return {"code": "sphstudy", "integrator": "kick-drift-kick", "particles": n,
            "steps": int(a["steps"]), "evaluations": evaluations,
            "per_step_in_source": 1, "groups": 1, "dt": TF / int(a["steps"]), "loop_s": loop,
            "evaluations_per_s": n * evaluations / loop, "time_to_solution_s": full,
            "classification": str(a["classification"])}


def _attrs(path: Path) -> dict:
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        return {k: ds.getncattr(k) for k in ds.ncattrs()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--pec-dt", type=float, nargs="+", default=[PYSPH_DT],
                        help="PySPH's PECIntegrator at each of these dt (default: the example's)")
    args = parser.parse_args()
    print(machine())
    print(f"{'threads':>7} {'code':>9} {'integrator':>15} {'dt':>8} {'steps':>6} {'evals':>6} "
          f"{'/step':>5} {'loops':>5} {'loop (s)':>8} {'evals/s':>9} {'to tf (s)':>9}  run")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for threads in args.threads:
            rows = [pysph(threads, work, "default", PYSPH_DT),
                    *(pysph(threads, work, "pec", dt) for dt in args.pec_dt)]
            rows.append(sphstudy_run(threads, work))
            for r in rows:
                print(f"{threads:7d} {r['code']:>9} {r['integrator']:>15} {r['dt']:8.2e} "
                      f"{r['steps']:6d} {r['evaluations']:6d} "
                      f"{r['evaluations'] / r['steps']:5.2f} {r['groups']:5d} "
                      f"{r['loop_s']:8.1f} {r['evaluations_per_s']:9.3g} "
                      f"{r['time_to_solution_s']:9.1f}  {r['classification']}", flush=True)
            ours, theirs = rows[-1], rows[:-1]
            best = max(theirs, key=lambda r: r["evaluations_per_s"])
            stable = [r for r in theirs if r["classification"].startswith("stable")]
            line = (f"{threads:7d} {'ratio':>9}  evaluations/s x"
                    f"{ours['evaluations_per_s'] / best['evaluations_per_s']:.2f} over PySPH's "
                    f"best ({best['integrator']}, dt {best['dt']:.2g}); time to solution x"
                    f"{theirs[0]['time_to_solution_s'] / ours['time_to_solution_s']:.2f} "
                    f"against its default")
            if stable:
                fastest = min(stable, key=lambda r: r["time_to_solution_s"])
                line += (f", x{fastest['time_to_solution_s'] / ours['time_to_solution_s']:.2f} "
                         f"against its fastest stable ({fastest['integrator']}, dt "
                         f"{fastest['dt']:.2g})")
            print(line, flush=True)


if __name__ == "__main__":
    main()
