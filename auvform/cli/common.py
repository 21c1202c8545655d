"""What every `auvform` command shares: the Typer `app` the commands register on, the stdout
and stderr consoles, the options declared once for several commands, and the helpers that turn
bad input or an unwritable output into one line and exit 2 (`_fail`, `_stdout_guard`,
`_check_output`). The commands live one per module beside this one (`auvform.cli`); this module
imports none of them.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer

from auvform._version import __version__

if TYPE_CHECKING:
    from rich.console import Console

    from auvform.config import FleetConfig

app = typer.Typer(
    name="auvform",
    help=(
        "Certify, tune and simulate leader-follower formation control of AUVs.\n\n"
        "Example: auvform certify configs/"
    ),
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
    rich_markup_mode=None,  # plain help and usage errors: rich is not imported for --help
    context_settings={"help_option_names": ["-h", "--help"]},
)

_consoles: dict[str, Console] = {}

UNWRAPPED = 1_000_000
"""The width of a console whose stream is not a terminal (a pipe, a file, a CI log): so wide
that no line is ever broken by rich; a terminal keeps its own width."""


def _is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # closed, or not a real stream
        return False


def console_for(file: Any = None, stderr: bool = False) -> Console:
    """A rich console on ``file`` (default stdout, or stderr): the terminal's width on a
    terminal, and `UNWRAPPED` elsewhere, so a log or a file gets whole lines (rich would wrap
    them at 80 columns, and a pipe's reader a sentence broken in two)."""
    from rich.console import Console

    stream = file if file is not None else (sys.stderr if stderr else sys.stdout)
    wide = None if _is_terminal(stream) else UNWRAPPED
    return Console(file=file, stderr=stderr, highlight=False, soft_wrap=False, width=wide)


def _out() -> Console:
    """The stdout console (created on first use: rich costs start-up time); one per kind of
    stream, since the commands' stdout is a terminal or not (`console_for`)."""
    key = "out-terminal" if _is_terminal(sys.stdout) else "out"
    if key not in _consoles:
        _consoles[key] = console_for()
    return _consoles[key]


def _err() -> Console:
    key = "err-terminal" if _is_terminal(sys.stderr) else "err"
    if key not in _consoles:
        _consoles[key] = console_for(stderr=True)
    return _consoles[key]


def _say(line: str) -> None:
    """One line on stderr, printed literally (no markup, no wrapping)."""
    _err().print(line, markup=False, highlight=False, soft_wrap=True)


def _warn(warnings: Sequence[str]) -> None:
    for w in warnings:
        _say(f"auvform: warning: {w}")


FORMATS_ALL = ("text", "json", "github", "junit")
FORMATS_TEXT_JSON = ("text", "json")

AlphaOption = Annotated[
    str | None, typer.Option("--alpha", metavar="A", help="Position gain α (overrides the file).")
]
BetaOption = Annotated[
    str | None, typer.Option("--beta", metavar="B", help="Velocity gain β (overrides the file).")
]
PeriodOption = Annotated[
    str | None, typer.Option("--T", metavar="T", help="Sampling period T in seconds.")
]
TextJsonFormat = Annotated[
    str, typer.Option("--format", "-f", metavar="text|json", help="Output format.")
]
FleetFileArgument = Annotated[Path, typer.Argument(help="A fleet file.")]
GridAxisOption = Annotated[str | None, typer.Option(help="START:STOP:NUM (inclusive) or a value.")]
QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No progress and no summary line.")
]
TimingsOption = Annotated[
    bool,
    typer.Option(
        "--timings",
        help="Add wall-clock times (a 'timings' field; without it the output is identical "
        "for identical input).",
    ),
]
ProgressOption = Annotated[
    bool | None,
    typer.Option(
        "--progress/--no-progress",
        help="Progress on stderr (default: only when stderr is a terminal).",
    ),
]

SimulateQuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="No progress on stderr.")]
EffortOption = Annotated[
    str,
    typer.Option(
        "--effort",
        metavar="N",
        help="Multiply every work budget by N (0.01–1e6; SDP, structured solver, product "
        "search, growth proofs, eigenvalues, exact arithmetic, sweep grid and certifying "
        "budget). Work units, never seconds: the same N gives the same answer on any "
        "machine. A step skipped for its budget says which N would run it.",
    ),
]


def _effort(text: str, fmt: str) -> float:
    """``--effort`` parsed (`auvform.options.parse_effort`), or one line and exit 2."""
    from auvform.options import OptionError, parse_effort

    try:
        return parse_effort(text)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)


def _version(value: bool) -> None:
    if value:
        sys.stdout.write(f"auvform {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Show the version."),
    ] = False,
) -> None:
    """Certify, tune and simulate leader-follower formation control of AUVs."""


def _fail(message: str, fmt: str | None = None, error: Any = None) -> NoReturn:
    """Bad input: one line on stderr (one per problem when ``error`` is a `ConfigError` of a
    file with several), an ``invalid`` document on stdout for JSON, exit 2."""
    several = getattr(error, "errors", ())
    lines = error.lines() if len(several) > 1 and str(error) == message else [message]
    for line in lines:
        _say(f"auvform: error: {line}")
    if fmt == "json":
        import json

        doc = {
            "verdict": "invalid",
            "message": message,
            "file": getattr(error, "file", None),
            "line": getattr(error, "line", None),
            "column": getattr(error, "column", None),
            "key": getattr(error, "key", None) or getattr(error, "flag", None),
        }
        if several:
            from auvform.report.json import problems_to_list

            doc["errors"] = problems_to_list(several)
            doc["errors_truncated"] = bool(getattr(error, "truncated", False))
        with _stdout_guard():
            _write_stdout(json.dumps(doc))
    raise typer.Exit(2)


def _unsupported(message: str, fmt: str | None = None) -> NoReturn:
    """A valid request this path does not answer (a large fleet's limits, docs/large.md): one
    line on stderr, an ``unsupported`` document on stdout for JSON, exit 1 (not an invalid
    input: the file and the options are valid)."""
    _say(f"auvform: not supported: {message}")
    if fmt == "json":
        import json

        with _stdout_guard():
            _write_stdout(json.dumps({"verdict": "unsupported", "message": message}))
    raise typer.Exit(1)


def _choice(value: str | None, flag: str, allowed: Sequence[str]) -> str:
    """One of ``allowed`` for ``flag``, or one line and exit 2."""
    from auvform.options import OptionError, parse_choice

    try:
        v = parse_choice(value, flag, allowed)
    except OptionError as exc:
        _fail(str(exc))
    assert v is not None
    return v


def _format(value: str | None, allowed: Sequence[str]) -> str:
    return _choice(value, "--format", allowed)


@contextlib.contextmanager
def _stdout_guard() -> Iterator[None]:
    """Turn a failure to write stdout (closed pipe, full device) into one line and exit 2."""
    try:
        yield
        sys.stdout.flush()
    except OSError as exc:
        from auvform.report.outputs import describe_os_error

        with contextlib.suppress(Exception):  # nothing more may reach the closed stream
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        with contextlib.suppress(Exception):
            sys.stderr.write(f"auvform: error: cannot write the output: {describe_os_error(exc)}\n")
            sys.stderr.flush()
        raise typer.Exit(2) from None


class _ClosedPipeGuard:
    """``sys.stdout`` for the console script: a reader that closes the pipe (``auvform certify
    configs/ | head -1``) ends the command with one line on stderr and exit 2, whichever
    writer was printing (a rich console, a JSON dump, a table). Without it Click turns the
    broken pipe into a silent exit 1, which reads as "rejected"."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def _closed(self) -> NoReturn:
        with contextlib.suppress(Exception):  # nothing more may reach the closed stream
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
        with contextlib.suppress(Exception):
            sys.stderr.write(
                "auvform: error: cannot write the output: the reader closed the pipe\n"
            )
            sys.stderr.flush()
        raise typer.Exit(2)

    def write(self, text: str) -> int:
        try:
            return int(self._stream.write(text))
        except BrokenPipeError:
            self._closed()

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._closed()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def guard_closed_pipe() -> None:
    """Install `_ClosedPipeGuard` on ``sys.stdout`` (once)."""
    if not isinstance(sys.stdout, _ClosedPipeGuard):
        sys.stdout = _ClosedPipeGuard(sys.stdout)


def _write_stdout(text: str) -> None:
    sys.stdout.write(text if text.endswith("\n") else text + "\n")


def _check_output(path: Path | None, flag: str, suffixes: Sequence[str] | None = None) -> None:
    """Refuse an output path before the work: a folder, a missing parent, a wrong suffix."""
    if path is None:
        return
    from auvform.report.outputs import OutputError, check_file_target

    try:
        check_file_target(path, flag, suffixes)
    except OutputError as exc:
        _fail(str(exc))


def _check_plot_dir(path: Path | None, flag: str = "--plot") -> None:
    """A folder of figures (`auvform.report.outputs.check_plot_dir`), checked before the work."""
    if path is None:
        return
    from auvform.report.outputs import OutputError, check_plot_dir

    try:
        check_plot_dir(path, flag)
    except OutputError as exc:
        _fail(str(exc))


def _say_figures(written: Sequence[Path], folder: Path) -> None:
    """``auvform: wrote 2 figures to out/: region.png, region.svg`` on stderr."""
    names = ", ".join(p.name for p in written)
    _say(f"auvform: wrote {len(written)} figures to {folder}: {names}")


def _write_or_fail(fn: Any, *args: Any, flag: str = "--plot") -> Any:
    """Call a writer; its `OutputError` (or an `OSError` from a figure library) is one line
    and exit 2."""
    from auvform.report.outputs import OutputError, describe_os_error

    try:
        return fn(*args)
    except OutputError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"{flag}: cannot write: {describe_os_error(exc)}")


def _gains(alpha: str | None, beta: str | None, T: str | None, fmt: str) -> tuple[Any, Any, Any]:
    """The --alpha/--beta/--T overrides, with the fleet file's bounds."""
    from auvform.options import OptionError, parse_gain

    try:
        return (parse_gain(alpha, "--alpha"), parse_gain(beta, "--beta"), parse_gain(T, "--T"))
    except OptionError as exc:
        _fail(str(exc), fmt, exc)


def _load(file: str) -> FleetConfig:
    """The fleet file, dense or large (every command takes both, docs: "Large fleets")."""
    from auvform.config import load

    return load(file)


def _progress_view(quiet: bool, forced: bool | None) -> Any:
    """Progress of the long phases on stderr (`auvform.report.progress.ProgressView`): bars on
    a terminal, plain lines with --progress elsewhere, nothing with -q or --no-progress."""
    from auvform.report.progress import ProgressView

    return ProgressView(_err(), quiet, forced)
