"""The ``twosphere`` command line: flags to a case (:func:`~twosphere_cli.cases.resolve`),
run (:func:`~twosphere_cli.runs.run`), written all or nothing
(:func:`~twosphere_cli.output.write_result`).  Results on stdout, messages on stderr; exit
0, 2 bad input (one line), 1 a failed computation, 128 + signum when interrupted.
"""

from __future__ import annotations

import contextlib
import functools
import os
import pathlib
import signal
import sys
from typing import Optional

import click
import numpy as np

from . import __version__, cases, chunks, output, reproduce, runs
from .solvers import resolve_method
from .studies.sweeps import velocity_chunk
from .data import column_docs, shipped_docs, toml_document
from .errors import UserError
from .signals import SIGNALS, interruptible
from .options import BadInput, Command, _formats, apply, command_options, flags_of, option

class Failed(click.ClickException):
    """A computation that failed: exit code 1."""

    exit_code = 1


class Group(click.Group):
    """Aliases (``sweep``, ``optimize``) and the mapping of exceptions to exit codes."""

    def get_command(self, ctx, name):
        return super().get_command(ctx, cases.canonical_command(name))

    def resolve_command(self, ctx, args):
        name, command, rest = super().resolve_command(ctx, args)
        return (command.name if command else name), command, rest

    def format_commands(self, ctx, formatter):
        """The command list with each command's aliases (``sweep-R, sweep``)."""
        names = [(name, self.get_command(ctx, name)) for name in self.list_commands(ctx)]
        labels = [(", ".join((name, *getattr(cases.COMMANDS.get(name), "aliases", ()))),
                   command) for name, command in names if command and not command.hidden]
        if labels:
            limit = formatter.width - 6 - max(len(label) for label, _ in labels)
            with formatter.section("Commands"):
                formatter.write_dl([(label, command.get_short_help_str(limit))
                                    for label, command in labels])

    def invoke(self, ctx):
        try:
            # the whole command, to its last line on stdout: a signal after the commit is
            # reported with the files it leaves in place, and its exit code
            with interruptible():
                return super().invoke(ctx)
        except (click.ClickException, click.exceptions.Exit, click.Abort):
            raise
        except KeyboardInterrupt as error:  # Ctrl-C, or signals.Interrupted for a signal
            message = getattr(error, "message", None) or (
                f"interrupted; {getattr(error, 'outcome', OUTCOME)}")
            click.echo(f"twosphere: {message}", err=True)
            ctx.exit(getattr(error, "exit_code", 128 + signal.SIGINT))
        except BrokenPipeError:  # stdout closed early (| head): nothing more to say
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            ctx.exit(128 + signal.SIGPIPE)
        except UserError as error:
            raise BadInput(str(error)) from None
        except Exception as error:  # a computation failed: one line, no traceback
            if os.environ.get("TWOSPHERE_DEBUG"):
                raise
            raise Failed(f"computation failed: {type(error).__name__}: {error} "
                         "(set TWOSPHERE_DEBUG=1 for a traceback)") from None


OUTCOME = "earlier outputs are unchanged"


class Progress:
    """Progress bars on stderr (``click.progressbar``), on a terminal only and not with
    ``--quiet``: ``progress(label, fraction)`` of every long step (a new label starts a new
    bar), :meth:`counter` for chunks of points."""

    #: Resolution of a bar driven by fractions.
    STEPS = 1000

    def __init__(self, quiet: bool = False) -> None:
        self.shown = not quiet and sys.stderr.isatty()
        self._bar, self._label = None, None

    def __call__(self, label: str, fraction: float) -> None:
        if not self.shown:
            return
        if label != self._label:
            self.close()
            self._bar = click.progressbar(length=self.STEPS, label=label, file=sys.stderr)
            self._bar.__enter__()  # drawn at 0 % at once
            self._label = label
        done = int(round(min(max(float(fraction), 0.0), 1.0) * self.STEPS))
        if done > self._bar.pos:
            self._bar.update(done - self._bar.pos)
        if done >= self.STEPS:
            self.close()

    def counter(self, label: str, total: int):
        """``update(n)``: ``n`` more of ``total`` done (a :func:`chunks.evaluate` hook)."""
        count = [0]

        def update(n: int) -> None:
            count[0] += n
            self(label, count[0] / max(total, 1))

        return update

    def close(self) -> None:
        """End the current bar (its line stays, at what it reached)."""
        if self._bar is not None:
            self._bar.__exit__(None, None, None)
        self._bar, self._label = None, None


def evaluator(options, progress: Optional[Progress] = None):
    """Velocity-table evaluation in chunks (:func:`~twosphere_cli.chunks.evaluate`), over
    ``--jobs`` or a Dask ``--scheduler``; the method says what a point costs."""
    jobs, scheduler = options.get("jobs", 1), options.get("scheduler")
    quiet = options.get("quiet", False)
    progress = Progress(quiet) if progress is None else progress

    @functools.cache  # each note (e.g. the --jobs cap) once a run
    def notify(note: str) -> None:
        if not quiet:
            click.echo(f"twosphere: {note}", err=True)

    def evaluate(*, model, method, method_options=None, **points):
        solver = resolve_method(method, **(method_options or {}))
        size = int(np.size(next(iter(points.values()))))
        chunk_size = chunks.chunk_size_for(solver.bytes_per_point(), solver.max_chunk_points)
        label = f"{getattr(model, 'name', model)} {solver.name}"
        try:
            return chunks.evaluate(
                velocity_chunk, points,
                options={"model": model, "method": method, "method_options": method_options},
                point_bytes=solver.bytes_per_point(), chunk_size=chunk_size, jobs=jobs,
                scheduler=scheduler, notify=notify, what=f"--method {solver.name}",
                progress=progress.counter(label, size) if size > chunk_size else None)
        finally:
            progress.close()

    return evaluate


def execute(command: str, ctx: click.Context, **options) -> None:
    """Resolve, run, write and report one command."""
    case = cases.resolve(command, reproduce.find_case(options.get("case")), flags_of(ctx),
                         force=options.get("force", False), version=__version__)
    parallel = runs.RECIPES[case.command].parallel(case)
    scheduler, jobs = options.get("scheduler"), options.get("jobs", 1)
    for flag, given in (("--jobs", jobs > 1), ("--scheduler", scheduler)):
        if given and not parallel:
            raise BadInput(f"{flag} does not apply here: only velocity tables (velocity, "
                           "sweep-R over R) are evaluated in chunks")
    if scheduler and scheduler.strip() != "local" and jobs > 1:
        raise BadInput(f"--jobs {jobs} does not apply with --scheduler {scheduler}: a Dask "
                       "cluster runs on its own workers (--jobs sets the workers of "
                       "--scheduler local)")
    quiet = options.get("quiet", False)
    with contextlib.closing(Progress(quiet)) as progress, reproduce.batch_run():
        result = runs.run(case, evaluate=evaluator(options, progress) if parallel else None,
                          progress=progress)
        paths = output.write_result(case, result, progress=progress) \
            if case.output.dir is not None else []
    click.echo(output.format_rows(result.stdout if result.stdout is not None else result.table,
                                  options.get("fmt", "table"), terminal=sys.stdout.isatty()))
    if not quiet:
        for message in result.messages:
            click.echo(f"twosphere: {message}", err=True)
        if paths:
            click.echo(f"wrote {', '.join(str(p) for p in paths)}", err=True)
        for note, count in output.note_counts(result.table).items():
            click.echo(f"warning: {count} row(s): {note}", err=True)


#: The --help texts of the commands below, beside those of the case commands.
HELP = toml_document("commands.toml")["help"]


@click.group(cls=Group, help=HELP["twosphere"],
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="twosphere")
def main() -> None:
    pass


def _add_command(spec: cases.CommandSpec) -> None:
    """The subcommand of a spec: its options and help from the spec, run by :func:`execute`."""
    @click.pass_context
    def callback(ctx, **options):
        execute(spec.name, ctx, **options)

    main.command(spec.name, cls=Command, help=spec.help)(apply(command_options(spec))(callback))


for _spec in cases.COMMANDS.values():
    _add_command(_spec)


@main.group("cases", invoke_without_command=True, help=HELP["cases"],
            short_help="The shipped case files: list them, or show one")
@click.pass_context
def cases_group(ctx):
    if ctx.invoked_subcommand is None:
        found = reproduce.shipped_cases()
        width = max(map(len, found))
        for name, path in found.items():
            case = cases.load_case(path)
            click.echo(f"{name:<{width}}  {case.get('command', ''):<13}  {case.get('title', '')}")


@cases_group.command("show", help=HELP["cases show"])
@click.argument("name")
def cases_show(name):
    _print_shipped(reproduce.shipped_cases(), name, name, "shipped case")


@main.command("docs", cls=Command, help=HELP["docs"])
@click.argument("name", required=False)
def docs_command(name):
    found = shipped_docs()
    if name is None:
        width = max(map(len, found))
        for key, entry in found.items():
            title = entry.read_text(encoding="utf-8").partition("\n")[0].lstrip("# ")
            click.echo(f"{key:<{width}}  {title}")
        return
    key = pathlib.PurePath(name).name.removesuffix(".md")  # docs/errata.md names it too
    _print_shipped(found, key, name, "document")


def _print_shipped(found: dict, key: str, typed: str, what: str) -> None:
    """Print the shipped file ``found[key]`` as it is, or refuse ``typed``, listing them."""
    if key not in found:
        raise BadInput(f"no {what} {typed!r}; known: {', '.join(found)}")
    click.echo(found[key].read_text(encoding="utf-8"), nl=False)


@main.command("columns", cls=Command, help=HELP["columns"])
@click.argument("command", required=False)
def columns_command(command):
    docs = column_docs()
    known = sorted({c for doc in docs.values() for c in doc["commands"]})
    wanted = cases.canonical_command(command) if command else None
    if wanted is not None and wanted not in known:
        raise BadInput(f"no command {command!r} writes columns; known: {', '.join(known)}")
    for name in (wanted,) if wanted else known:
        click.echo(f"{name}:")
        for column, doc in docs.items():
            if name in doc["commands"]:
                unit = f" [{doc['unit']}]" if doc["unit"] else ""
                click.echo(f"  {column}{unit}: {doc['meaning']}")


@main.command("reproduce", cls=Command, help=HELP["reproduce"])
@apply([option("--out", "out_dir", default="outputs", show_default=True, type=click.Path(),
               group="Output", help="output directory"),
        option("--only", group="Output", help="comma-separated case names, e.g. fig05,table1"),
        option("--style", metavar="NAME|PATH", group="Output",
               help="figure style of every figure instead of the cases' (paper, talk, or a "
               ".mplstyle file)"),
        option("--fig-format", "fig_formats", group="Output", metavar="FORMATS",
               callback=lambda ctx, param, value: value and _formats(value),
               help="figure formats of every figure, e.g. pdf,svg (png, pdf, svg; default "
               "png)"),
        option("--check", is_flag=True, group="Output",
               help="exit 1 if a published value differs beyond its printed digits without a "
               "documented note (a CI gate)"),
        option("--quiet", "-q", is_flag=True, group="Output", help="no messages on stderr"),
        option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
               group="Parallel", help="worker processes, one study (case) at a time each; "
               "the outputs are the same")])
def reproduce_command(out_dir, only, style, fig_formats, check, quiet, jobs):
    log = None if quiet else (lambda line: click.echo(line, err=True))
    progress = Progress(quiet)  # on a terminal: each case as it starts, and its long steps
    announce = (lambda line: click.echo(line, err=True)) if progress.shown else None
    try:
        with contextlib.closing(progress), reproduce.batch_run():
            outcome = reproduce.reproduce(out_dir, only=only, log=log, style=style, jobs=jobs,
                                          progress=progress, announce=announce,
                                          figure_formats=fig_formats)
            click.echo(outcome.summary)
    except KeyboardInterrupt as error:
        written = getattr(error, "written", ())
        error.outcome = (f"every output and the report were written into {out_dir}" if any(
            pathlib.Path(p).name == "reproduction.md" for p in written) else
            "cases written before the interrupt are kept; no report was written")
        raise
    if check and outcome.failures:
        raise Failed(f"{outcome.failures} published value(s) differ without a documented "
                     "note (see reproduction.md)")


def run() -> None:
    """The ``twosphere`` program: :func:`main`, except that a run a signal stopped (its
    outputs settled, its message said) ends at once with ``128 + signum``, skipping the
    interpreter's finalization as the signal's own action would: CI saw a native library
    abort there (SIGABRT, "PyThreadState_Get ... finalizing") after SIGTERM."""
    try:
        main()
    except SystemExit as stop:
        if stop.code not in {128 + signum for signum in SIGNALS}:
            raise
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # a closed pipe: nothing more to say
                pass
        os._exit(stop.code)


if __name__ == "__main__":
    run()
