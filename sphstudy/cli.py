"""The ``sphstudy`` command line: validate, run, schema, import-sphinx, plot, study, report
and fit.

Exit codes: 0 success; 1 a spec that cannot be used (file, field path and reason are
printed); 2 usage errors (typer's own); 3 a run that ended unstable (its result file is
still written, with the status and reason); 130 interrupted (a restart dump is kept).
"""

import os
import sys
import threading
import time
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.text import Text

from .io.atomic import write_text
from .io.sphinx import import_file, render_spec_yaml
from .runner import restart_path, run as run_spec
from .runner.scene import build_scene
from .schema import write_schemas
from .spec import SpecError, load_spec

#: The committed JSON Schema directory (specs written here point at it).
SCHEMA_DIR = Path(__file__).resolve().parents[1] / "schemas"

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Parameter studies of impacts on partially coupled objects with SPH.")
err = Console(stderr=True)

EXIT_SPEC, EXIT_UNSTABLE, EXIT_INTERRUPTED = 1, 3, 130


def _fail(exc, path):
    """Print a spec error, one problem a line, verbatim, and exit 1."""
    if exc.source is None:
        exc.source = str(path)
    for line in exc.lines():
        err.print(Text.assemble(("error", "red"), ": ", line), highlight=False, soft_wrap=True)
    raise typer.Exit(EXIT_SPEC)


def _load(path):
    """Load and fully check a spec (particles included), or exit 1 with the problems."""
    try:
        spec = load_spec(path)
        scene = build_scene(spec)
    except SpecError as exc:
        _fail(exc, path)
    return spec, scene


@app.command()
def validate(spec: Path = typer.Argument(..., help="Run spec (YAML).")):
    """Check a run spec, particles included, and print what it builds."""
    s, scene = _load(spec)
    counts = {n: int((scene.state.mat == k).sum()) for k, n in enumerate(scene.region_names)}
    typer.echo(f"{spec}: valid; {len(scene.state.m)} particles at spacing {scene.spacing:.6g} "
               f"({', '.join(f'{n} {c}' for n, c in counts.items())})")


class _StepsPerSecond(ProgressColumn):
    def render(self, task):
        rate = task.fields.get("rate")
        return Text(f"{rate:,.0f} steps/s" if rate else "", style="cyan")


@app.command()
def run(
    spec: Path = typer.Argument(..., help="Run spec (YAML)."),
    output: Path = typer.Option(..., "-o", "--output", help="Result file (netCDF4)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing result file."),
    resume: bool = typer.Option(False, "--resume", help="Continue from the last restart dump."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
):
    """Run a spec and write one netCDF4 result file."""
    s, _ = _load(spec)
    resuming = resume and restart_path(output).exists()  # continues the unfinished output
    if output.exists() and not overwrite and not resuming:
        err.print(Text.assemble(("error", "red"), f": {output} exists; pass --overwrite to replace it"))
        raise typer.Exit(EXIT_SPEC)
    if resume and not resuming:
        err.print(f"no restart dump at {restart_path(output)}; starting from t = 0", markup=False)
    progress = Progress(TextColumn("[bold]t = {task.fields[t]:.4g}"), BarColumn(),
                        TextColumn("{task.percentage:>5.1f}%"), TextColumn("step {task.fields[step]}"),
                        _StepsPerSecond(), TimeRemainingColumn(), console=err, disable=quiet,
                        transient=False)
    clock = {"t0": time.perf_counter(), "step0": None}

    def report(state, max_time):
        if clock["step0"] is None:
            clock["step0"] = state.step
        elapsed = time.perf_counter() - clock["t0"]
        progress.update(task, completed=state.t, t=state.t, step=state.step,
                        rate=(state.step - clock["step0"]) / elapsed if elapsed > 0 else 0.0)

    with progress:
        task = progress.add_task("run", total=s.control.max_time, t=0.0, step=0, rate=0.0)
        try:
            tree = run_spec(s, output, resume=resume, overwrite=overwrite, progress=report,
                            command=["sphstudy", *sys.argv[1:]])
        except KeyboardInterrupt:
            err.print(f"interrupted; resume with --resume (restart dump {restart_path(output)})",
                      markup=False)
            raise typer.Exit(EXIT_INTERRUPTED)
        except SpecError as exc:
            _fail(exc, spec)
    with tree:
        a = dict(tree.attrs)
    msg = (f"{output}: {a['status']} at t = {a['end_time']:.6g} after {a['steps']} steps, "
           f"{a['wall_time']:.1f} s wall, {a['particle_steps_per_second']:.3g} particle-steps/s")
    if a["status"] != "completed":
        err.print(Text(f"{msg}\nreason: {a['reason']}", style="yellow"))
        raise typer.Exit(EXIT_UNSTABLE)
    typer.echo(msg)


@app.command()
def schema(directory: Path = typer.Option(Path("schemas"), "-d", "--directory",
                                          help="Where to write the JSON Schema files.")):
    """Write the JSON Schema of run specs (for editors and validation)."""
    for path in write_schemas(directory):
        typer.echo(str(path))


@app.command("import-sphinx")
def import_sphinx(
    deck: Path = typer.Argument(..., help="SPHINX input deck."),
    output: Path = typer.Option(..., "-o", "--output", help="Run spec to write (YAML)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing spec."),
):
    """Translate a SPHINX input deck into a run spec; unsupported keywords are warned about."""
    if output.exists() and not overwrite:
        err.print(Text.assemble(("error", "red"), f": {output} exists; pass --overwrite to replace it"))
        raise typer.Exit(EXIT_SPEC)
    try:
        spec, warnings = import_file(deck)
    except SpecError as exc:
        _fail(exc, deck)
    schema = Path(os.path.relpath(SCHEMA_DIR / "run_spec.schema.json", output.resolve().parent))
    text = render_spec_yaml(spec, warnings, deck.name, schema_path=schema.as_posix())
    write_text(output, text)
    for line in warnings:
        err.print(Text.assemble(("warning", "yellow"), f": {deck}: {line}"), highlight=False,
                  soft_wrap=True)
    typer.echo(f"{output}: written ({len(warnings)} warnings)")


@app.command()
def plot(
    result: Path = typer.Argument(..., help="Result file (netCDF4) of a run."),
    color: str = typer.Option("region", "--color", help="region, group, or a dumped variable."),
    time_: list[float] = typer.Option(None, "--time", help="Snapshot time to draw (repeatable)."),
    history: list[str] = typer.Option(None, "--history", help="History variable (repeatable)."),
    out_dir: Path = typer.Option(None, "-o", "--output-dir", help="Where to write the PNGs."),
):
    """Draw a run's snapshots (coloured by region, group or a variable) and its history."""
    from .plotting import plot_result  # matplotlib only when plotting

    if not result.exists():
        err.print(Text.assemble(("error", "red"), f": {result}: file not found"))
        raise typer.Exit(EXIT_SPEC)
    try:
        paths = plot_result(result, out_dir=out_dir, color=color, times=time_, history=history)
    except ValueError as exc:
        err.print(Text.assemble(("error", "red"), f": {result}: {exc}"))
        raise typer.Exit(EXIT_SPEC)
    for path in paths:
        typer.echo(str(path))


@app.command()
def study(
    study_file: Path = typer.Argument(..., help="Study spec (YAML)."),
    output: Path = typer.Option(..., "-o", "--output", help="Study directory (cases/ and study.nc)."),
    workers: int = typer.Option(None, "--workers", min=1,
                                help="Local worker processes (default: the number of CPUs)."),
    scheduler: str = typer.Option(None, "--scheduler",
                                  help="Address of a Dask distributed scheduler to run the cases on."),
    force: bool = typer.Option(False, "--force", help="Rerun every case, finished or not."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
):
    """Run every case of a study (skipping finished ones) and collect DIR/study.nc."""
    from .study import CaseStore, load_study, run_study

    try:
        s = load_study(study_file)
    except SpecError as exc:
        _fail(exc, study_file)
    unique = s.unique()
    typer.echo(f"{study_file}: {len(s.cases)} cases, {len(unique)} unique runs -> {output}")
    progress = Progress(TextColumn("[bold]cases"), BarColumn(),
                        TextColumn("{task.completed}/{task.total}"), TextColumn("{task.fields[last]}"),
                        TimeRemainingColumn(), TextColumn("{task.fields[running]}"),
                        console=err, disable=quiet, transient=False)

    def report(done, total, key, result):
        progress.update(task, completed=done, last=f"{key} {result['status']}")

    def watch_running(stop):
        while not stop.wait(1.0):
            now = CaseStore(output).running()
            progress.update(task, running="running: " + ", ".join(
                f"{key[:8]} {100 * frac:.0f}%" for key, frac in now.items()) if now else "")

    stop = threading.Event()
    with progress:
        task = progress.add_task("study", total=len(unique), last="", running="")
        watcher = threading.Thread(target=watch_running, args=(stop,), daemon=True)
        watcher.start()
        try:
            outcome = run_study(s, output, workers=workers, scheduler=scheduler, force=force,
                                progress=report, command=["sphstudy", *sys.argv[1:]])
        except KeyboardInterrupt:
            err.print("interrupted; finished cases are kept, run the study again to continue",
                      markup=False)
            raise typer.Exit(EXIT_INTERRUPTED)
        finally:
            stop.set()
            watcher.join()
            progress.update(task, running="")
    typer.echo(f"{output}: ran {outcome.ran}, skipped {outcome.skipped}, failed {outcome.failed}, "
               f"unstable {outcome.unstable} of {outcome.total} unique runs; "
               f"dataset {outcome.dataset}")


@app.command()
def report(directory: Path = typer.Argument(..., help="Study directory (holding study.nc).")):
    """Print a study's cases (and, for a verification study, its convergence orders and
    error per run time) and write its figures (PNG) into the directory."""
    from .study.collect import open_study, study_path
    from .study.report import case_table, write_report
    from .verify.convergence import convergence_table

    if not study_path(directory).is_file():
        err.print(Text.assemble(("error", "red"), f": {study_path(directory)}: file not found"))
        raise typer.Exit(EXIT_SPEC)
    ds = open_study(directory)
    console = Console(width=200)
    console.print(case_table(ds))
    table = convergence_table(ds)
    if table is not None:
        console.print(table)
    for path in write_report(ds, directory):
        typer.echo(str(path))


@app.command()
def fit(
    fit_file: Path = typer.Argument(..., help="Fit spec (YAML)."),
    output: Path = typer.Option(..., "-o", "--output",
                                help="Fit directory (cases/, fit.nc, report.md and PNGs)."),
    workers: int = typer.Option(None, "--workers", min=1,
                                help="Local worker processes (default: the number of CPUs)."),
    scheduler: str = typer.Option(None, "--scheduler",
                                  help="Address of a Dask distributed scheduler to run the cases on."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress lines."),
):
    """Fit one or two run-spec fields to a reference run or a measured series (finished
    runs reused) and write DIR/fit.nc and DIR/report.md; exit 3 when a fit found no
    optimum (no grid point gave a usable run)."""
    from .fit import load_fit, run_fit

    try:
        f = load_fit(fit_file)
    except SpecError as exc:
        _fail(exc, fit_file)
    fields = ", ".join(p.field for p in f.parameters)
    typer.echo(f"{fit_file}: {len(f.points)} fit(s) of {fields} -> {output}")

    def say(line):
        if not quiet:
            err.print(line, markup=False, highlight=False, soft_wrap=True)

    try:
        outcome = run_fit(f, output, workers=workers, scheduler=scheduler, progress=say,
                          command=["sphstudy", *sys.argv[1:]])
    except KeyboardInterrupt:
        err.print("interrupted; finished runs are kept, run the fit again to continue",
                  markup=False)
        raise typer.Exit(EXIT_INTERRUPTED)
    except SpecError as exc:
        _fail(exc, fit_file)
    for j, point in enumerate(f.points):
        result = outcome.results[j]
        where = ", ".join(f"{k}={v}" for k, v in point.values.items())
        if result.optimum is None:
            err.print(Text(f"{where or 'fit'}: no optimum ({result.message})", style="yellow"))
            continue
        best = outcome.optimum_index(j)
        shown = ", ".join(f"{p.field} = {v:.6g} ± {u:.2g}" for p, v, u in
                          zip(f.parameters, result.optimum, outcome.uncertainty[j]))
        typer.echo(f"{where + ': ' if where else ''}{shown} (objective "
                   f"{outcome.objective[j, best]:.4g})")
    typer.echo(f"{output}: ran {outcome.ran}, reused {outcome.reused} runs; "
               f"{outcome.dataset}, {outcome.report[0]}")
    if any(result.optimum is None for result in outcome.results):
        raise typer.Exit(EXIT_UNSTABLE)
