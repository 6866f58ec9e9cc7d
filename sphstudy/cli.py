"""The ``sphstudy`` command line: validate, run, schema, import-sphinx, plot, export, study,
report and fit.

Exit codes:

- 0 success;
- 1 an input that cannot be used: a spec, study, fit or deck (file, field path or line and
  column, and reason are printed), an existing output without ``--overwrite``, a study
  too large without ``--yes``;
- 2 usage errors (typer's own);
- 3 a run that ended unstable (its result file is still written, with the status and
  reason), or a fit that found no optimum;
- 4 a study in which a case failed (the others are kept; the reasons are in the dataset);
- 5 an output that cannot be written (a missing or read-only folder, a full disk); what
  was computed up to the last dump is kept;
- 70 an internal error: a bug in sphstudy, reported in one line (``SPHSTUDY_DEBUG=1``
  prints the traceback);
- 130 stopped by SIGINT (Ctrl-C), 143 by SIGTERM (a batch scheduler): the step finishes,
  a restart dump is written, and rerunning with ``--resume`` (a study: rerunning it)
  continues.
"""

import functools
import math
import os
import signal
import sys
import tempfile
import threading
import time
import traceback
from pathlib import Path

import click
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.text import Text

from . import signals
from .io.atomic import WriteError, write_text
from .io.export import ExportFormat
from .io.sphinx import import_file, render_spec_yaml
from .spec import SpecError, load_spec
from .spec.loading import file_kind, load_yaml, read_text

#: The committed JSON Schema directory (specs written here point at it).
SCHEMA_DIR = Path(__file__).resolve().parents[1] / "schemas"

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Parameter studies of impacts on partially coupled objects with SPH.")
err = Console(stderr=True)

EXIT_SPEC, EXIT_UNSTABLE, EXIT_FAILED, EXIT_WRITE, EXIT_INTERNAL = 1, 3, 4, 5, 70
#: Cases a study may have before ``sphstudy study`` asks for ``--yes``.
CONFIRM_CASES = 10_000


def command(*args, **kwargs):
    """``app.command`` for a function whose failures reach the user as one line each and an
    exit code (see the module docstring), never as a traceback."""

    def register(fn):
        @functools.wraps(fn)
        def guarded(*a, **k):
            try:
                with signals.raising():  # SIGTERM, like Ctrl-C, where no run defers it
                    return fn(*a, **k)
            except (typer.Exit, typer.Abort, click.exceptions.Exit, click.ClickException,
                    click.exceptions.Abort):
                raise
            except KeyboardInterrupt as exc:
                err.print(_stopped(exc), markup=False)
                raise typer.Exit(signals.exit_code(exc))
            except WriteError as exc:
                _error(str(exc))
                raise typer.Exit(EXIT_WRITE)
            except Exception as exc:  # noqa: BLE001 -- a bug: one line, not a traceback
                if os.environ.get("SPHSTUDY_DEBUG"):
                    traceback.print_exc()
                _error(f"internal error ({type(exc).__name__}: {exc}); this is a bug in "
                       "sphstudy: please report it with the command and its input files "
                       "(SPHSTUDY_DEBUG=1 prints the traceback)")
                raise typer.Exit(EXIT_INTERNAL)

        return app.command(*args, **kwargs)(guarded)

    return register


def _error(line):
    err.print(Text.assemble(("error", "red"), ": ", line), highlight=False, soft_wrap=True)


def _warn(line):
    err.print(Text.assemble(("warning", "yellow"), ": ", line), highlight=False, soft_wrap=True)


def _first_line(exc):
    """An exception's message up to its first line break (xarray's run on with links)."""
    return (str(exc).splitlines() or [type(exc).__name__])[0]


def _stopped(exc):
    return "terminated (SIGTERM)" if getattr(exc, "signum", None) == signal.SIGTERM \
        else "interrupted"


def _writable_file(path):
    """Refuse, before anything runs, a result whose folder is missing or cannot be written."""
    folder = path.resolve().parent
    if not folder.is_dir():
        raise WriteError(path, f"{folder} is not a folder" if folder.exists()
                         else f"folder {folder} does not exist")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise WriteError(path, exc) from exc


def _writable_folder(path):
    """Create the output folder `path` (in an existing folder) and check it takes files."""
    _writable_file(path)
    try:
        path.mkdir(exist_ok=True)
    except OSError as exc:
        raise WriteError(path, exc) from exc
    _writable_file(path / "probe")


def _fail(exc, path):
    """Print a spec error, one problem a line, verbatim, and exit 1."""
    if exc.source is None:
        exc.source = str(path)
    for line in exc.lines():
        _error(line)
    raise typer.Exit(EXIT_SPEC)


def _load(path):
    """Load and fully check a spec (particles included), or exit 1 with the problems."""
    from .runner.scene import build_scene  # the solver (numba): only where particles are built

    try:
        spec = load_spec(path)
        scene = build_scene(spec)
    except SpecError as exc:
        _fail(exc, path)
    return spec, scene


@command()
def validate(spec: Path = typer.Argument(..., help="Run, study or fit spec (YAML).")):
    """Check a run spec (particles included), a study spec (its cases and unique runs,
    each run's particles) or a fit spec, and print what it holds; nothing runs."""
    try:
        kind = file_kind(load_yaml(read_text(spec, "YAML"), str(spec)))
    except SpecError as exc:
        _fail(exc, spec)
    {"run": _validate_run, "study": _validate_study, "fit": _validate_fit}[kind](spec)


def _validate_run(path):
    _, scene = _load(path)
    typer.echo(f"{path}: valid run spec; {_particles(scene)}")


def _particles(scene):
    counts = {n: int((scene.state.mat == k).sum()) for k, n in enumerate(scene.region_names)}
    return (f"{len(scene.state.m)} particles at spacing {scene.spacing:.6g} "
            f"({', '.join(f'{n} {c}' for n, c in counts.items())})")


def _validate_study(path):
    from .runner.scene import build_scene
    from .study import MAX_CASES, load_study

    try:
        s = load_study(path, max_cases=MAX_CASES)
    except SpecError as exc:
        _fail(exc, path)
    unique = s.unique_cases()
    typer.echo(f"{path}: valid study spec; {len(s.cases)} cases, {len(unique)} unique runs")
    for case in s.cases:
        label = ", ".join(f"{f}={v}" for f, v in case.values.items())
        typer.echo(f"  {case.key}  {label}")
    for key, case in unique.items():  # the particles of each run, up to the first bad one
        try:
            build_scene(case.spec)
        except SpecError as exc:
            label = ", ".join(f"{f}={v}" for f, v in case.values.items())
            _fail(SpecError([(p, f"case {label}: {r}") for p, r in exc.problems]), path)
    typer.echo(f"{path}: every unique run builds its particles")


def _validate_fit(path):
    from .fit import load_fit

    try:
        f = load_fit(path)
    except SpecError as exc:
        _fail(exc, path)
    fields = ", ".join(p.field for p in f.parameters)
    typer.echo(f"{path}: valid fit spec; {len(f.points)} fit(s) of {fields}")


class _StepsPerSecond(ProgressColumn):
    def render(self, task):
        rate = task.fields.get("rate")
        return Text(f"{rate:,.0f} steps/s" if rate else "", style="cyan")


@command()
def run(
    spec: Path = typer.Argument(..., help="Run spec (YAML)."),
    output: Path = typer.Option(..., "-o", "--output", help="Result file (netCDF4)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing result file."),
    resume: bool = typer.Option(False, "--resume", help="Continue from the last restart dump."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
):
    """Run a spec and write one netCDF4 result file (streamed to OUTPUT.part, renamed
    when the run ends)."""
    from .runner.loop import partial_path, run_to_file
    from .runner.restart import restart_path

    s, _ = _load(spec)
    resuming = resume and restart_path(output).exists()  # continues the unfinished output
    if output.exists() and not overwrite and not resuming:
        _error(f"{output} exists; pass --overwrite to replace it")
        raise typer.Exit(EXIT_SPEC)
    _writable_file(output)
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
            a = run_to_file(s, output, resume=resume, overwrite=overwrite, progress=report,
                            command=["sphstudy", *sys.argv[1:]])
        except KeyboardInterrupt as exc:
            err.print(f"{_stopped(exc)}; resume with --resume (unfinished result "
                      f"{partial_path(output)}, restart dump {restart_path(output)})", markup=False)
            raise typer.Exit(signals.exit_code(exc))
        except WriteError as exc:
            kept = [p for p in (partial_path(output), restart_path(output)) if p.exists()]
            _error(f"{exc}; " + (f"kept {' and '.join(map(str, kept))}: make room and rerun "
                                 "with --resume" if kept else "nothing was kept"))
            raise typer.Exit(EXIT_WRITE)
        except SpecError as exc:
            _fail(exc, spec)
    for line in filter(None, str(a.get("warnings", "")).split("\n")):
        _warn(f"{output}: {line}")
    msg = (f"{output}: {a['status']} at t = {a['end_time']:.6g} after {a['steps']} steps, "
           f"{a['wall_time']:.1f} s wall, {a['particle_steps_per_second']:.3g} particle-steps/s")
    if a["status"] != "completed":
        err.print(Text(f"{msg}\nreason: {a['reason']}", style="yellow"))
        raise typer.Exit(EXIT_UNSTABLE)
    typer.echo(msg)


@command()
def schema(directory: Path = typer.Option(Path("schemas"), "-d", "--directory",
                                          help="Where to write the JSON Schema files.")):
    """Write the JSON Schema of run specs (for editors and validation)."""
    from .schema import write_schemas

    for path in write_schemas(directory):
        typer.echo(str(path))


@command("import-sphinx")
def import_sphinx(
    deck: Path = typer.Argument(..., help="SPHINX input deck."),
    output: Path = typer.Option(..., "-o", "--output", help="Run spec to write (YAML)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing spec."),
):
    """Translate a SPHINX input deck into a run spec; unsupported keywords are warned about."""
    if output.exists() and not overwrite:
        _error(f"{output} exists; pass --overwrite to replace it")
        raise typer.Exit(EXIT_SPEC)
    try:
        spec, warnings = import_file(deck)
    except SpecError as exc:
        _fail(exc, deck)
    schema = Path(os.path.relpath(SCHEMA_DIR / "run_spec.schema.json", output.resolve().parent))
    text = render_spec_yaml(spec, warnings, deck.name, schema_path=schema.as_posix())
    write_text(output, text)
    for line in warnings:
        _warn(f"{deck}: {line}")
    typer.echo(f"{output}: written ({len(warnings)} warnings)")


@command()
def plot(
    result: Path = typer.Argument(..., help="Result file (netCDF4) of a run."),
    color: str = typer.Option("region", "--color", help="region, group, or a dumped variable."),
    time_: list[float] = typer.Option(None, "--time", help="Snapshot time to draw (repeatable)."),
    history: list[str] = typer.Option(None, "--history", help="History variable (repeatable)."),
    slice_: str = typer.Option(None, "--slice", metavar="AXIS=OFFSET",
                               help="3D: draw the particles in a slab about the plane AXIS = "
                               "OFFSET (axis x, y or z; offset in the result's length unit), "
                               "e.g. z=0 (the default view)."),
    thickness: float = typer.Option(None, "--thickness",
                                    help="3D: slab thickness of --slice (default 1.5 lattice "
                                    "spacings)."),
    projection: str = typer.Option(None, "--projection", metavar="AXIS",
                                   help="3D: draw every particle projected along AXIS (x, y or "
                                   "z), the nearest to the viewer on top; not with --slice."),
    xlim: tuple[float, float] = typer.Option(None, "--xlim", metavar="MIN MAX",
                                             help="Window of the panels' horizontal axis "
                                             "(position units); only the particles inside "
                                             "are drawn and set the colour scale."),
    ylim: tuple[float, float] = typer.Option(None, "--ylim", metavar="MIN MAX",
                                             help="Window of the vertical axis, as --xlim "
                                             "(2D and 3D results)."),
    out_dir: Path = typer.Option(None, "-o", "--output-dir", help="Where to write the PNGs."),
):
    """Draw a run's snapshots (coloured by region, group or a variable) and its history; a
    3D run as a slice (default: through z = 0) or, with --projection, a projection, each
    panel's title saying which, and a view asked for explicitly named in the figure's
    file name (RESULT_snapshots_COLOR_slice_x0.1.png, ..._projection_z.png)."""
    from .plotting import parse_slice, plot_result  # matplotlib only when plotting

    slice_at = None
    if slice_ is not None:
        try:
            slice_at = parse_slice(slice_)
        except ValueError as exc:
            _error(f"--slice: {exc}")
            raise typer.Exit(EXIT_SPEC)
    if projection is not None and projection.strip().lower() not in ("x", "y", "z"):
        _error(f"--projection: axis {projection!r} is not one of x, y, z")
        raise typer.Exit(EXIT_SPEC)
    if slice_at is not None and projection is not None:
        _error("--slice and --projection exclude each other: give one")
        raise typer.Exit(EXIT_SPEC)
    if thickness is not None and projection is not None:
        _error("--thickness is the slab of a --slice; a --projection takes none")
        raise typer.Exit(EXIT_SPEC)
    if thickness is not None and not (0 < thickness < float("inf")):  # nan fails too
        _error(f"--thickness: must be a positive length, got {thickness}")
        raise typer.Exit(EXIT_SPEC)
    for name, lim in (("--xlim", xlim), ("--ylim", ylim)):
        if lim is not None and not (all(map(math.isfinite, lim)) and lim[0] < lim[1]):
            _error(f"{name}: give MIN MAX, finite and MIN < MAX; got {lim[0]} {lim[1]}")
            raise typer.Exit(EXIT_SPEC)
    if not result.exists():
        _error(f"{result}: file not found")
        raise typer.Exit(EXIT_SPEC)
    try:
        paths = plot_result(result, out_dir=out_dir, color=color, times=time_, history=history,
                            ax_limits=(xlim, ylim), slice_at=slice_at, thickness=thickness,
                            projection=projection.strip().lower() if projection else None)
    except (OSError, ValueError) as exc:  # not a netCDF file, or not a result's
        _error(f"{result}: {_first_line(exc)}")
        raise typer.Exit(EXIT_SPEC)
    for path in paths:
        typer.echo(str(path))


@command()
def export(
    result: Path = typer.Argument(..., help="Result file (netCDF4) of a run."),
    format_: ExportFormat = typer.Option(ExportFormat.vtu, "--format",
                                         help="vtu: one .vtu per snapshot and a .pvd series "
                                         "(ParaView)."),
    output: Path = typer.Option(None, "-o", "--output",
                                help="Folder to write (default: RESULT's stem + _vtu, beside it)."),
    force: bool = typer.Option(False, "--force", "--overwrite",
                               help="Replace an earlier export in that folder."),
):
    """Write a run's snapshots for other tools: one VTU file per snapshot time and a PVD
    series (particles as vertices, every snapshot variable as point data), into a folder
    that appears whole when the export ends."""
    from .io import export as exporting

    if not result.exists():
        _error(f"{result}: file not found")
        raise typer.Exit(EXIT_SPEC)
    target = output if output is not None else exporting.default_output(result, format_)
    try:
        with exporting.open_result(result) as tree:
            exporting.check_output(target, force)
            _writable_file(target)
            paths = exporting.export(tree, target, format_, force=force, name=result.name)
    except (exporting.NotAResult, exporting.ExportRefused) as exc:
        _error(str(exc))
        raise typer.Exit(EXIT_SPEC)
    typer.echo(f"{target}: {len(paths) - 1} snapshot files and {paths[-1].name}")


@command()
def study(
    study_file: Path = typer.Argument(..., help="Study spec (YAML)."),
    output: Path = typer.Option(..., "-o", "--output", help="Study directory (cases/ and study.nc)."),
    workers: int = typer.Option(None, "--workers", min=1,
                                help="Local worker processes (default: the number of CPUs)."),
    scheduler: str = typer.Option(None, "--scheduler",
                                  help="Address of a Dask distributed scheduler to run the cases on."),
    force: bool = typer.Option(False, "--force", help="Rerun every case, finished or not."),
    yes: bool = typer.Option(False, "--yes", help=f"Run a study of more than {CONFIRM_CASES:,} "
                             "cases."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
):
    """Run every case of a study (skipping finished ones, resuming interrupted ones) and
    collect DIR/study.nc; exit 4 when a case failed."""
    from .study import MAX_CASES, CaseStore, TooManyCases, load_study, run_study

    try:
        s = load_study(study_file, max_cases=MAX_CASES if yes else CONFIRM_CASES)
    except TooManyCases as exc:
        _error(f"{study_file}: the study has {exc.count:,} cases, more than "
               f"{CONFIRM_CASES:,}; pass --yes to run them")
        raise typer.Exit(EXIT_SPEC)
    except SpecError as exc:
        _fail(exc, study_file)
    _writable_folder(output)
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
        except KeyboardInterrupt as exc:
            err.print(f"{_stopped(exc)}; finished cases are kept, and running ones dumped: run "
                      "the study again to continue", markup=False)
            raise typer.Exit(signals.exit_code(exc))
        finally:
            stop.set()
            watcher.join()
            progress.update(task, running="")
    typer.echo(f"{output}: ran {outcome.ran}, skipped {outcome.skipped}, failed {outcome.failed}, "
               f"unstable {outcome.unstable} of {outcome.total} unique runs; "
               f"dataset {outcome.dataset}")
    if outcome.failed:
        for key, result in outcome.results.items():
            if result["status"] == "failed":
                _error(f"case {key} failed: {result['reason']}")
        raise typer.Exit(EXIT_FAILED)


@command()
def report(directory: Path = typer.Argument(..., help="Study directory (holding study.nc).")):
    """Print a study's cases (and, for a verification study, its convergence orders and
    error per run time) and write its figures (PNG) into the directory."""
    from .study.collect import open_study, study_path
    from .study.report import case_table, write_report
    from .verify.convergence import convergence_table

    if not study_path(directory).is_file():
        _error(f"{study_path(directory)}: file not found")
        raise typer.Exit(EXIT_SPEC)
    try:
        ds = open_study(directory)
    except (OSError, ValueError) as exc:  # not a netCDF file, or not a study's
        _error(f"{study_path(directory)}: cannot be read as a study dataset ({_first_line(exc)})")
        raise typer.Exit(EXIT_SPEC)
    console = Console(width=200)
    console.print(case_table(ds))
    table = convergence_table(ds)
    if table is not None:
        console.print(table)
    for path in write_report(ds, directory):
        typer.echo(str(path))


@command()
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
    _writable_folder(output)
    fields = ", ".join(p.field for p in f.parameters)
    typer.echo(f"{fit_file}: {len(f.points)} fit(s) of {fields} -> {output}")

    def say(line):
        if not quiet:
            err.print(line, markup=False, highlight=False, soft_wrap=True)

    try:
        outcome = run_fit(f, output, workers=workers, scheduler=scheduler, progress=say,
                          command=["sphstudy", *sys.argv[1:]])
    except KeyboardInterrupt as exc:
        err.print(f"{_stopped(exc)}; finished runs are kept, run the fit again to continue",
                  markup=False)
        raise typer.Exit(signals.exit_code(exc))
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
