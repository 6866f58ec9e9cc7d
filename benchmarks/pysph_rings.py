"""PySPH 1.0b2 and sphstudy side by side on the colliding rubber rings.

PySPH's ``examples/solid_mech/rings.py`` (Gray, Monaghan & Swift 2001: E = 1e7 Pa,
nu = 0.3975, rings of radii 3 and 4 cm meeting at 0.059 c0 each, dx = 0.5 mm, h = 1.5 dx,
artificial stress epsilon 0.3, n 4, a fixed dt of 1e-8 s to tf = 5e-5 s; 17.6k particles)
against ``studies/stability/rings.yaml`` at the same spacing, h and end time (its own
CFL time step). PySPH is installed into its own virtual environment,
``benchmarks/.venv-pysph`` (never a dependency of sphstudy; the first time builds it,
about 3.5 minutes), and its example is copied and patched (numpy 2: ``pa.G[0]``,
``pa.E[0]``, ``pa.nu[0]`` in its one format string), not the package.

Reported per thread count: particle evaluations per second (particles x force
evaluations / seconds of the time loop; both integrators evaluate forces once per step),
from PySPH's own "Run took" and from sphstudy's run-loop clock; and time to solution, the
wall time of the whole command to tf with compiled code cached (each code's start-up
included).

Usage: ``python benchmarks/pysph_rings.py [--threads 1 2]``.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / "benchmarks" / ".venv-pysph"
RINGS = ROOT / "studies" / "stability" / "rings.yaml"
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


def pysph(threads: int, work: Path) -> dict:
    python = pysph_python()
    example = patched_example(python, work)
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
    mode = ["--openmp"] if threads > 1 else ["--no-openmp"]
    cmd = [str(python), str(example), *mode, "--disable-output", "-d", str(work / "out")]
    _timed([*cmd, "--tf", str(10 * PYSPH_DT)], env, work)  # generate and compile the code
    full, log = _timed([*cmd, "--tf", str(TF)], env, work)
    n = int(re.search(r"with (\d+) particles", log).group(1))
    loop = float(re.search(r"Run took: ([0-9.eE+-]+) secs", log).group(1))
    steps = round(TF / PYSPH_DT)
    return {"particles": n, "steps": steps, "dt": PYSPH_DT, "evaluations_per_s": n * steps / loop,
            "time_to_solution_s": full}


def sphstudy_run(threads: int, work: Path) -> dict:
    spec = work / "rings.yaml"
    text = RINGS.read_text().replace("particles: {spacing: 0.001}", "particles: {spacing: 0.0005}")
    text = text.replace("control: {max_time: 1.5e-4}", f"control: {{max_time: {TF}}}")
    spec.write_text(text)
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    out = work / "rings.nc"
    cli = Path(sys.executable).with_name("sphstudy")
    cmd = [str(cli), "run", str(spec), "-o", str(out), "--overwrite", "--quiet"]
    _timed(cmd, env, work)  # warm the numba cache
    full, _ = _timed(cmd, env, work)
    import xarray as xr

    with xr.open_datatree(out) as tree:
        a = dict(tree.attrs)
    return {"particles": int(a["nparticles"]), "steps": int(a["steps"]),
            "dt": TF / int(a["steps"]), "evaluations_per_s": float(a["particle_steps_per_second"]),
            "time_to_solution_s": full, "classification": a["classification"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    print(f"{'threads':>7} {'code':>9} {'particles':>9} {'steps':>6} {'mean dt':>8} "
          f"{'evals/s':>9} {'to tf (s)':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for threads in args.threads:
            rows = {"PySPH": pysph(threads, Path(tmp)), "sphstudy": sphstudy_run(threads, Path(tmp))}
            for code, r in rows.items():
                print(f"{threads:7d} {code:>9} {r['particles']:9d} {r['steps']:6d} "
                      f"{r['dt']:8.2e} {r['evaluations_per_s']:9.3g} "
                      f"{r['time_to_solution_s']:9.1f}", flush=True)
            p, s = rows["PySPH"], rows["sphstudy"]
            print(f"{threads:7d} {'ratio':>9}  evaluations/s x{s['evaluations_per_s'] / p['evaluations_per_s']:.2f}, "
                  f"time to solution x{p['time_to_solution_s'] / s['time_to_solution_s']:.2f} "
                  f"(sphstudy: {s['classification']})", flush=True)


if __name__ == "__main__":
    main()
