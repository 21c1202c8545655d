"""The `auvform` command line: parse the options, call the core, hand the result to a renderer.

No numerics and no formatting live here: renderers and file writers are in `auvform.report`,
option parsing in `auvform.options`, the sweep's ranking in `auvform.tuning`. Results go to
stdout; progress, warnings and errors go to stderr, so ``auvform certify -f json configs/ >
out.json`` stays clean. Heavy modules (numpy, scipy, cvxpy, matplotlib, and auvform's own
numerical core) are imported inside the commands that use them, so ``auvform --help``,
``--version`` and ``schema`` start fast (bench/startup.py).

Exit codes: 0 success (certified, converged, reachable), 1 a negative answer (rejected or
inconclusive, not converged, unreachable, no certified sweep point), 2 invalid input or usage,
or an output that cannot be written. Each command's ``--help`` says what 0 and 1 mean for it.
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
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


def _out() -> Console:
    """The stdout console (created on first use: rich costs start-up time)."""
    if "out" not in _consoles:
        from rich.console import Console

        _consoles["out"] = Console(highlight=False, soft_wrap=False)
    return _consoles["out"]


def _err() -> Console:
    if "err" not in _consoles:
        from rich.console import Console

        _consoles["err"] = Console(stderr=True, highlight=False)
    return _consoles["err"]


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
ProgressOption = Annotated[
    bool | None,
    typer.Option(
        "--progress/--no-progress",
        help="Progress on stderr (default: only when stderr is a terminal).",
    ),
]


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


# --------------------------------------------------------------------------- shared helpers

DEFAULT_EXCLUDES = (".*", "venv", "env", "node_modules", "__pycache__", "site-packages")
"""Folder names skipped when a folder is walked (hidden ones, ``.venv``, ``.git``, …)."""


def expand_paths(paths: Sequence[Path], exclude: Sequence[str] = ()) -> list[str]:
    """Files as given; folders become every ``*.yaml`` / ``*.yml`` below them, sorted.

    A walk skips hidden files and folders (``.git``, ``.venv``, ``.pre-commit-hooks.yaml``),
    the common environments (`DEFAULT_EXCLUDES`) and anything matching an ``--exclude`` glob
    (matched against the name and against the path relative to the folder walked). Files named
    explicitly are always taken.
    """
    files: list[str] = []
    for p in paths:
        if not (p.is_dir() and p.suffix.lower() not in (".yaml", ".yml")):
            files.append(str(p))
            continue
        found: list[str] = []
        for root, dirs, names in os.walk(p):
            rel_root = Path(root).relative_to(p)

            def skipped(name: str, rel_root: Path = rel_root) -> bool:
                rel = (rel_root / name).as_posix()
                return any(fnmatch.fnmatch(name, g) for g in DEFAULT_EXCLUDES) or any(
                    fnmatch.fnmatch(name, g) or fnmatch.fnmatch(rel, g) for g in exclude
                )

            dirs[:] = sorted(d for d in dirs if not skipped(d))
            for name in names:
                if Path(name).suffix.lower() in (".yaml", ".yml") and not skipped(name):
                    found.append(str(Path(root) / name))
        files.extend(sorted(found))
    return files


def _fail(message: str, fmt: str | None = None, error: Any = None) -> NoReturn:
    """Bad input: one line on stderr, an ``invalid`` document on stdout for JSON, exit 2."""
    _say(f"auvform: error: {message}")
    if fmt == "json":
        import json

        doc = {
            "verdict": "invalid",
            "message": message,
            "file": getattr(error, "file", None),
            "line": getattr(error, "line", None),
            "key": getattr(error, "key", None) or getattr(error, "flag", None),
        }
        with _stdout_guard():
            _write_stdout(json.dumps(doc))
    raise typer.Exit(2)


def _format(value: str | None, allowed: Sequence[str]) -> str:
    from auvform.options import OptionError, parse_choice

    try:
        v = parse_choice(value, "--format", allowed)
    except OptionError as exc:
        _fail(str(exc))
    assert v is not None
    return v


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


def _write_or_fail(fn: Any, *args: Any) -> Any:
    from auvform.report.outputs import OutputError

    try:
        return fn(*args)
    except OutputError as exc:
        _fail(str(exc))


def _gains(alpha: str | None, beta: str | None, T: str | None, fmt: str) -> tuple[Any, Any, Any]:
    """The --alpha/--beta/--T overrides, with the fleet file's bounds."""
    from auvform.options import OptionError, parse_gain

    try:
        return (parse_gain(alpha, "--alpha"), parse_gain(beta, "--beta"), parse_gain(T, "--T"))
    except OptionError as exc:
        _fail(str(exc), fmt, exc)


def _load(file: str, large: bool = False) -> FleetConfig:
    from auvform.config import ConfigError, load

    fleet = load(file)
    if fleet.sparse and not large:  # a large fleet (auvform.large): only some commands take it
        raise ConfigError(
            fleet.path,
            fleet.line_of("followers"),
            "followers",
            f"{fleet.followers} followers: only certify, topology, simulate and sweep take "
            'fleets above the dense limit (README "Large fleets")',
            fleet.columns.get("followers"),
        )
    return fleet


def _progress_view(quiet: bool, forced: bool | None) -> Any:
    """Progress of the long phases on stderr (`auvform.report.progress.ProgressView`): bars on
    a terminal, plain lines with --progress elsewhere, nothing with -q or --no-progress."""
    from auvform.report.progress import ProgressView

    return ProgressView(_err(), quiet, forced)


# --------------------------------------------------------------------------- certify


@app.command()
def certify(
    paths: Annotated[
        list[Path], typer.Argument(help="Fleet files or folders (every *.yaml/*.yml below).")
    ],
    alpha: AlphaOption = None,
    beta: BetaOption = None,
    T: PeriodOption = None,
    format: Annotated[
        str | None,
        typer.Option(
            "--format",
            "-f",
            metavar="text|json|github|junit",
            help="Output format (github by default on GitHub Actions).",
        ),
    ] = None,
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write the report to this file.")
    ] = None,
    simulate: Annotated[
        bool, typer.Option("--simulate/--no-simulate", help="Confirm each verdict by simulation.")
    ] = True,
    search_depth: Annotated[
        str,
        typer.Option(metavar="K", help="Longest switching product searched for a witness (1–40)."),
    ] = "8",
    product_work: Annotated[
        str,
        typer.Option(
            metavar="W",
            help="Work allowed per product search, in N³ units of matrix work (not seconds: "
            "verdicts never depend on the machine's speed); at least 1e6.",
        ),
    ] = "4e9",
    save_certificate: Annotated[
        Path | None,
        typer.Option(
            help="Write the verified certificate of one fleet file to this .json file (see "
            "`auvform verify`); a .npz name keeps the array dump of the Lyapunov matrices."
        ),
    ] = None,
    certificates: Annotated[
        Path | None,
        typer.Option(
            "--certificates",
            metavar="DIR",
            help="Folder of stored certificates DIR/<stem>.cert.json: reuse each one that "
            "still verifies against its file, solve (and store) the others.",
        ),
    ] = None,
    exclude: Annotated[
        list[str] | None,
        typer.Option(
            "--exclude",
            metavar="GLOB",
            help="Skip files and folders matching GLOB in folder walks (repeatable). Hidden "
            "ones, venv, node_modules and __pycache__ are always skipped.",
        ),
    ] = None,
    quiet: QuietOption = False,
    progress: ProgressOption = None,
) -> None:
    """Certify that each fleet holds formation: certified, rejected (with a witness) or inconclusive.

    Each file's result is printed as soon as it is decided, in the order given.

    Exit codes: 0 every file certified; 1 some file rejected or inconclusive; 2 some file invalid,
    a bad option, or an output that cannot be written.

    Example: auvform certify configs/paper-example-3.yaml --format json
    """
    from auvform.certification import CertifyOptions

    fmt, gains, depth, work, files = _check_certify_options(
        paths,
        exclude,
        format,
        (alpha, beta, T),
        (search_depth, product_work),
        (output, save_certificate, certificates),
    )
    opts = CertifyOptions(simulate=simulate, search_depth=depth, product_work=work)
    results, fleets = _certify_files(
        files, fmt, gains, opts, output, certificates, _progress_view(quiet, progress)
    )
    if save_certificate is not None:
        _store_certificates(results, fleets, save_certificate)
    raise typer.Exit(_certify_summary(results, quiet))


def _check_certify_options(
    paths: list[Path],
    exclude: list[str] | None,
    format: str | None,
    gain_texts: tuple[str | None, str | None, str | None],
    search: tuple[str, str],
    outputs: tuple[Path | None, Path | None, Path | None],
) -> tuple[str, tuple[Any, Any, Any], int, float, list[str]]:
    """``certify``'s options checked (one line and exit 2 on a bad one): the format, the gain
    overrides, the search depth and work, and the fleet files."""
    from auvform.options import OptionError, parse_integer, parse_number

    alpha, beta, T = gain_texts
    search_depth, product_work = search
    output, save_certificate, certificates = outputs

    fmt = _format(
        format or ("github" if os.environ.get("GITHUB_ACTIONS") == "true" else "text"), FORMATS_ALL
    )
    gains = _gains(alpha, beta, T, fmt)
    try:
        depth = parse_integer(search_depth, "--search-depth", lo=1, hi=40)
        work = parse_number(product_work, "--product-work", lo=1e6, lo_inclusive=True)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    _check_output(output, "--output")
    _check_output(save_certificate, "--save-certificate", (".npz", ".json"))
    if certificates is not None and (alpha, beta, T) != (None, None, None):
        _fail(
            "--certificates cannot be combined with --alpha/--beta/--T (the store is keyed by file)",
            fmt,
        )
    if certificates is not None and certificates.exists() and not certificates.is_dir():
        _fail(f"--certificates: {str(certificates)!r} is not a folder", fmt)
    files = expand_paths(paths, exclude or ())
    if not files:
        _fail("no *.yaml or *.yml files found in " + ", ".join(map(str, paths)), fmt)
    if _json_certificate(save_certificate) and len(files) != 1:
        _fail("--save-certificate FILE.json takes one fleet file; use --certificates DIR", fmt)
    assert depth is not None and work is not None
    return fmt, gains, depth, work, files


def _json_certificate(save_certificate: Path | None) -> bool:
    """Whether ``--save-certificate`` names a ``.json`` certificate (not a ``.npz`` dump)."""
    return save_certificate is not None and save_certificate.suffix.lower() == ".json"


def _certify_files(
    files: list[str],
    fmt: str,
    gains: tuple[Any, Any, Any],
    opts: Any,
    output: Path | None,
    certificates: Path | None,
    bar: Any,
) -> tuple[list[Any], dict[int, FleetConfig]]:
    """Certify each file in order, streaming each result as it is decided: the results, and the
    fleets by result index (for ``--save-certificate FILE.json``)."""
    from auvform.report.outputs import describe_os_error

    sink = None  # the -o file, opened before the work (a folder or missing parent is told at once)
    if output is not None:
        try:
            sink = open(output, "w", encoding="utf-8")
        except OSError as exc:
            _fail(f"--output: cannot write {str(output)!r}: {describe_os_error(exc)}")
    stream = _ResultStream(fmt, sink, output)
    if certificates is not None:
        stream.certificate_status = []
    results: list[Any] = []
    seconds: list[float] = []
    warnings: list[str] = []
    fleets: dict[int, FleetConfig] = {}  # result index -> fleet, for --save-certificate FILE.json
    with _stdout_guard():
        for i, f in enumerate(files, 1):
            t0 = time.perf_counter()
            with bar.phase(f"certifying {f} ({i}/{len(files)})"):
                r, status = _certify_one(f, i - 1, gains, opts, certificates, fleets, warnings)
            seconds.append(time.perf_counter() - t0)
            results.append(r)
            if stream.certificate_status is not None:
                stream.certificate_status.append(status)
            stream.add(r, fleets.get(i - 1))
        stream.finish(results, seconds, warnings)
    return results, fleets


def _certify_one(
    f: str,
    index: int,
    gains: tuple[Any, Any, Any],
    opts: Any,
    certificates: Path | None,
    fleets: dict[int, FleetConfig],
    warnings: list[str],
) -> tuple[Any, str | None]:
    """One file's result and certificate-store status; an invalid file or an internal error
    becomes its result (told on stderr), never an exception that stops the gate."""
    from auvform.certification import certify as run_certify
    from auvform.certification import internal_error_result, invalid_result
    from auvform.config import ConfigError
    from auvform.lint import fleet_warnings

    status: str | None = None
    try:
        fleet = _load(f, large=True).with_gains(*gains)
        if fleet.sparse:  # a large fleet: the sparse path of auvform.large
            from auvform.large import certify_large

            return certify_large(fleet, opts), None
        fleets[index] = fleet
        w = fleet_warnings(fleet)
        _warn(w)
        warnings += w
        if certificates is not None:
            from auvform.gate import certify_with_store

            outcome = certify_with_store(fleet, certificates, opts)
            r, status = outcome.result, outcome.status
        else:
            r = run_certify(fleet, opts)
    except ConfigError as exc:
        r = invalid_result(exc)
        _say(f"auvform: error: {exc}")
    except Exception as exc:  # a bug: never certify, never hide it, never stop the gate
        r = internal_error_result(f, exc)
        _say(f"auvform: internal error (please report): {f}: {type(exc).__name__}: {exc}")
    return r, status


def _store_certificates(
    results: list[Any], fleets: dict[int, FleetConfig], save_certificate: Path
) -> None:
    """``--save-certificate``: one file's JSON certificate, or the ``.npz`` array dump."""
    if _json_certificate(save_certificate):
        _save_json_certificate(results[0], fleets.get(0), save_certificate)
        return
    from auvform.report.outputs import OutputError
    from auvform.report.writers import save_certificates

    try:
        n = save_certificates(results, save_certificate, "--save-certificate")
    except OutputError as exc:
        _fail(str(exc))
    if n:
        _say(f"auvform: wrote {n} arrays to {save_certificate}")
    else:
        _say(
            "auvform: warning: no certificate to save (nothing was certified by a Lyapunov "
            f"function); {save_certificate} not written"
        )


def _certify_summary(results: list[Any], quiet: bool) -> int:
    """The summary line on stderr (unless quiet) and the exit code: 2 some file invalid, 0 every
    file certified, else 1."""
    counts = {
        v: sum(r.verdict == v for r in results)
        for v in ("certified", "rejected", "inconclusive", "invalid")
    }
    if not quiet:
        _say(
            f"{counts['certified']} certified, {counts['rejected']} rejected, "
            f"{counts['inconclusive']} inconclusive, {counts['invalid']} invalid "
            f"in {len(results)} file{'s' if len(results) != 1 else ''}"
        )
    return 2 if counts["invalid"] else (0 if counts["certified"] == len(results) else 1)


def _save_json_certificate(result: Any, fleet: FleetConfig | None, path: Path) -> None:
    """``--save-certificate FILE.json``: the verified certificate or witness of one file
    (`auvform.gate.save_certificate`), or one line saying why none is written (exit unchanged)."""
    if fleet is None:  # the file was invalid: already reported
        return
    from auvform.gate import save_certificate

    written, why = save_certificate(result, fleet, path)
    if written:
        _say(f"auvform: wrote the certificate {path}")
    else:
        _say(f"auvform: warning: no certificate written to {path}: {why}")


class _ResultStream:
    """Prints each result as it is decided (text, github); JSON and JUnit are one document,
    written when every file is done. Failures to write the -o file become one line and exit 2;
    failures on stdout propagate to `_stdout_guard`.

    ``certificate_status`` (with ``--certificates``): per result "reused", "solved",
    "re-solved" or None (invalid file), written into the JSON document as ``"certificate"``.
    """

    def __init__(self, fmt: str, sink: Any, output: Path | None) -> None:
        self.fmt = fmt
        self.sink = sink
        self.output = output
        self.certificate_status: list[str | None] | None = None
        self.delays: list[dict[str, Any] | None] = []  # delays given in seconds, per result
        if fmt == "text" and sink is not None:
            from rich.console import Console

            self.console = Console(file=sink, highlight=False, width=120)
        elif fmt == "text":
            self.console = _out()

    @contextlib.contextmanager
    def _writing(self) -> Iterator[None]:
        if self.sink is None:
            yield
            sys.stdout.flush()
            return
        try:
            yield
            if not self.sink.closed:
                self.sink.flush()
        except OSError as exc:
            from auvform.report.outputs import describe_os_error

            with contextlib.suppress(OSError):
                self.sink.close()
            _fail(f"--output: cannot write {str(self.output)!r}: {describe_os_error(exc)}")

    def _write(self, text: str) -> None:
        fh = self.sink if self.sink is not None else sys.stdout
        if text:
            fh.write(text if text.endswith("\n") else text + "\n")

    def add(self, r: Any, fleet: FleetConfig | None = None) -> None:
        about = None  # a delay given in seconds: the samples it became, said with the result
        if fleet is not None and fleet.delay is not None and fleet.delay.seconds is not None:
            from auvform.report.json import delay_to_dict

            about = delay_to_dict(fleet.delay, fleet.gains.T)
        self.delays.append(about)
        with self._writing():
            if self.fmt == "text":
                from auvform.report.text import render_result

                render_result(r, self.console, [about["text"]] if about else [])
            elif self.fmt == "github":
                from auvform.report.github import render_github

                self._write(render_github([r]))

    def finish(self, results: Sequence[Any], seconds: Sequence[float], warnings: list[str]) -> None:
        with self._writing():
            if self.fmt == "json":
                from auvform.report.json import results_to_json

                text = results_to_json(results, warnings)
                if self.certificate_status is not None or any(self.delays):
                    import json

                    doc = json.loads(text)
                    for entry, status in zip(doc["results"], self.certificate_status or []):
                        entry["certificate"] = status
                    for entry, delay in zip(doc["results"], self.delays):
                        if delay is not None:
                            entry["delay"] = delay
                    text = json.dumps(doc, indent=2, allow_nan=False)
                self._write(text)
            elif self.fmt == "junit":
                from auvform.report.junit import render_junit

                self._write(render_junit(results, seconds))
        if self.sink is not None:
            with self._writing():
                self.sink.close()


# --------------------------------------------------------------------------- topology


@app.command()
def topology(
    file: FleetFileArgument,
    format: TextJsonFormat = "text",
) -> None:
    """Show each topology: links, reachability, eigenvalues of B + L.

    Exit codes: 0 every follower reaches the leader in every topology; 1 some cannot; 2 invalid
    file or option.

    Example: auvform topology configs/paper-example-2.yaml
    """
    fmt = _format(format, FORMATS_TEXT_JSON)
    import json

    from auvform.config import ConfigError
    from auvform.report.json import jsonable
    from auvform.report.text import render_topology
    from auvform.topology import analyze_topology

    try:
        fleet = _load(str(file), large=True)
    except ConfigError as exc:
        _fail(str(exc), fmt, exc)
    if fleet.sparse:
        from auvform.report.large import large_topology

        raise typer.Exit(large_topology(fleet, fmt, _out(), _write_stdout))
    analyses = [analyze_topology(t) for t in fleet.topologies]
    with _stdout_guard():
        if fmt == "json":
            doc = {
                "file": fleet.path,
                "name": fleet.name,
                "followers": fleet.followers,
                "topologies": [
                    {
                        "name": a.name,
                        "leader": list(a.leader),
                        "edges": [list(e) for e in a.edges],
                        "undirected": a.undirected,
                        "reachable": a.reachable,
                        "unreachable": list(a.unreachable),
                        "eigenvalues": [[z.real, z.imag] for z in a.eigenvalues],
                    }
                    for a in analyses
                ],
            }
            _write_stdout(json.dumps(jsonable(doc), indent=2))
        else:
            render_topology(fleet.path, analyses, _out())
    raise typer.Exit(0 if all(a.reachable for a in analyses) else 1)


# --------------------------------------------------------------------------- schema


@app.command()
def schema() -> None:
    """Print the JSON Schema (draft 2020-12) of the fleet file format, for editors.

    Exit code 0.

    Example: auvform schema > fleet.schema.json
    """
    import json

    from auvform.schema import fleet_schema

    with _stdout_guard():
        _write_stdout(json.dumps(fleet_schema(), indent=2))


def main() -> None:
    """Console-script entry point.

    ``auvform schema`` alone is answered without building the Typer command: Typer 0.29 imports
    pydantic (about as long as the rest of start-up together) to convert the parameters of any
    subcommand it invokes, and the schema has none. The output is the same (tested).
    """
    if sys.argv[1:] == ["schema"]:
        try:
            schema()
        except typer.Exit as exc:
            sys.exit(exc.exit_code)
        return
    app()


# --------------------------------------------------------------------------- simulate


# simulate's options, declared once here so the command stays a short list of names
RunsOption = Annotated[
    str | None, typer.Option(metavar="N", help="Monte-Carlo runs (seeded), 1–10000.")
]
PlotDirOption = Annotated[
    Path | None,
    typer.Option(help="Write PNG and SVG figures into this folder (created, not its parents)."),
]
SaveOption = Annotated[
    Path | None, typer.Option(help="Write run 0's trajectories to FILE.npz or FILE.csv.")
]
PathOption = Annotated[
    str | None,
    typer.Option(metavar="P", help="Leader path: paper-2d, paper-3d, line, waypoints."),
]
DurationOption = Annotated[str | None, typer.Option(metavar="S", help="Seconds to simulate.")]
SeedOption = Annotated[
    str | None, typer.Option(metavar="K", help="Seed for initial states and delay draws.")
]
DelayScheduleOption = Annotated[
    str | None,
    typer.Option(
        metavar="S",
        help="random, max, constant, constant:D, witness, or a comma list like 3,4,2.",
    ),
]
TopologyScheduleOption = Annotated[
    str | None,
    typer.Option(metavar="S", help="random, witness, or name:samples,name:samples."),
]
ToleranceOption = Annotated[
    str | None, typer.Option(metavar="M", help="Formation tolerance in metres.")
]
PlantOption = Annotated[
    str,
    typer.Option(
        metavar="double-integrator|remus100",
        help="double-integrator (the paper's model (7)) or remus100.",
    ),
]
ParamsOption = Annotated[
    str | None,
    typer.Option(
        metavar="prestero|prestero-neutral|fossen",
        help="REMUS parameter set (default prestero-neutral with real actuators, prestero "
        "with --actuation full).",
    ),
]
SaturationOption = Annotated[
    bool, typer.Option("--saturation/--no-saturation", help="Fin and thrust limits (remus100).")
]
LagOption = Annotated[
    str | None,
    typer.Option(metavar="S", help="First-order actuator lag in seconds (remus100)."),
]
SubstepsOption = Annotated[
    str, typer.Option(metavar="N", help="RK4 substeps per sample period (remus100), 1–1000.")
]
ActuationOption = Annotated[
    str,
    typer.Option(
        metavar="real|full",
        help="remus100: real (propeller, rudder, stern planes under guidance and autopilots) "
        "or full (the paper's linearization with virtual sway and heave thrusters).",
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        metavar="ADDRESS",
        help="Dask distributed scheduler: run the remus100 runs there in chunks "
        "(needs the 'cluster' extra).",
    ),
]
SimulateQuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="No progress on stderr.")]


@app.command()
def simulate(
    file: FleetFileArgument,
    runs: RunsOption = None,
    plot: PlotDirOption = None,
    save: SaveOption = None,
    format: TextJsonFormat = "text",
    path: PathOption = None,
    duration: DurationOption = None,
    seed: SeedOption = None,
    delay_schedule: DelayScheduleOption = None,
    topology_schedule: TopologyScheduleOption = None,
    tolerance: ToleranceOption = None,
    alpha: AlphaOption = None,
    beta: BetaOption = None,
    T: PeriodOption = None,
    plant: PlantOption = "double-integrator",
    params: ParamsOption = None,
    saturation: SaturationOption = True,
    lag: LagOption = None,
    substeps: SubstepsOption = "4",
    actuation: ActuationOption = "real",
    scheduler: SchedulerOption = None,
    quiet: SimulateQuietOption = False,
    progress: ProgressOption = None,
) -> None:
    """Simulate the fleet in closed loop: trajectories, errors and honest formation metrics.

    Settling is the last entry into the tolerance band; a run whose error grows is DIVERGING,
    one past 10⁸ m DIVERGED. With --plant remus100 the fleet is a nonlinear 5-DOF torpedo AUV:
    by default flown with its real actuators (the consensus law makes each vehicle's reference,
    autopilots track it; docs/remus.md); with --actuation full under the paper's feedback
    linearization (run 0 only), where T_v and T_w are virtual thrusters.

    Exit codes: 0 every run converged (stays in the tolerance band to the end, error not
    growing); 1 some run did not; 2 invalid file or option, or an output that cannot be written.

    Example: auvform simulate configs/paper-example-1.yaml --plot out/
    """
    o = _parse_simulate_options(
        format,
        (alpha, beta, T),
        (runs, duration, seed, tolerance, path),
        (plant, actuation, params, scheduler, lag, substeps, saturation),
        (delay_schedule, topology_schedule),
    )
    _check_simulate_outputs(plot, save)
    fleet, warnings = _simulation_fleet(file, o)
    if fleet.sparse:  # a large fleet: sampled sparse simulation (auvform.large)
        from auvform.report.large import large_simulation

        unsupported = (plot, save, o.delay_schedule, o.topology_schedule, o.overrides.get("path"))
        if any(x is not None for x in unsupported) or o.plant != "double-integrator":
            _fail(
                "--plot, --save, --path, the schedules and --plant remus100 are not supported "
                "for large fleets",
                o.fmt,
            )
        try:
            with _stdout_guard():
                code = large_simulation(fleet, o.overrides, o.fmt, _out(), _write_stdout)
        except ValueError as exc:
            _fail(str(exc), o.fmt)
        raise typer.Exit(code)
    result = _run_simulation(file, fleet, o, warnings, _progress_view(quiet, progress))
    summary = _write_simulation_outputs(result, fleet, warnings, plot, save, o.fmt)
    raise typer.Exit(0 if summary["converged"] else 1)


@dataclass(frozen=True)
class _SimulateOptions:
    """``simulate``'s parsed options: the format, gain overrides, `spec_from_fleet` overrides
    and the plant choices (``overrides`` gains the schedules once the fleet is loaded)."""

    fmt: str
    gains: tuple[Any, Any, Any]
    overrides: dict[str, Any]
    plant: str
    actuation: str
    params: str
    lag: float | None
    substeps: int
    saturation: bool
    scheduler: str | None
    delay_schedule: str | None
    topology_schedule: str | None
    delay: Any


def _parse_simulate_options(
    format: str,
    gain_texts: tuple[str | None, str | None, str | None],
    spec_texts: tuple[str | None, str | None, str | None, str | None, str | None],
    plant_texts: tuple[str, str, str | None, str | None, str | None, str, bool],
    schedules: tuple[str | None, str | None],
) -> _SimulateOptions:
    """Parse ``simulate``'s options (one line and exit 2 on a bad one)."""
    from auvform.options import (
        OptionError,
        parse_choice,
        parse_integer,
        parse_number,
        parse_simulation_option,
    )

    runs, duration, seed, tolerance, path = spec_texts
    plant, actuation, params, scheduler, lag, substeps, saturation = plant_texts
    delay_schedule, topology_schedule = schedules
    fmt = _format(format, FORMATS_TEXT_JSON)
    a, b, t = _gains(*gain_texts, fmt)
    try:
        # the rules of the file's simulation section (auvform.options, shared with config)
        overrides: dict[str, Any] = {
            key: parse_simulation_option(f"--{key}", text)
            for key, text in (
                ("runs", runs),
                ("duration", duration),
                ("seed", seed),
                ("tolerance", tolerance),
            )
        }
        plant_v = parse_choice(plant, "--plant", ("double-integrator", "remus100"))
        actuation_v = parse_choice(actuation, "--actuation", ("real", "full"))
        params_v = parse_choice(
            params or ("prestero-neutral" if actuation_v == "real" else "prestero"),
            "--params",
            ("prestero", "prestero-neutral", "fossen"),
        )
        if scheduler is not None and not (plant_v == "remus100" and actuation_v == "real"):
            raise OptionError("--scheduler", "only with --plant remus100 (real actuation)")
        lag_v = parse_number(lag, "--lag", hi=1e3, lo_inclusive=True)
        substeps_v = parse_integer(substeps, "--substeps", lo=1, hi=1000)
        # both parsed from non-None text (params has a default above, substeps one in the flag)
        assert params_v is not None and substeps_v is not None
        if path is not None:
            from auvform.paths import PATHS

            overrides["path"] = parse_simulation_option("--path", path, paths=PATHS)
        delay_v = parse_simulation_option("--delay-schedule", delay_schedule)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    assert plant_v is not None and actuation_v is not None
    return _SimulateOptions(
        fmt,
        (a, b, t),
        overrides,
        plant_v,
        actuation_v,
        params_v,
        lag_v,
        substeps_v,
        saturation,
        scheduler,
        delay_schedule,
        topology_schedule,
        delay_v,
    )


def _check_simulate_outputs(plot: Path | None, save: Path | None) -> None:
    """``--plot`` must be a folder that can be created, ``--save`` a writable .npz/.csv."""
    if plot is not None:
        from auvform.report.outputs import OutputError, check_dir_target

        try:
            check_dir_target(plot, "--plot")
        except OutputError as exc:
            _fail(str(exc))
    _check_output(save, "--save", (".npz", ".csv"))


def _simulation_fleet(file: Path, o: _SimulateOptions) -> tuple[FleetConfig, list[str]]:
    """Load the fleet with the gain overrides, add the schedules to ``o.overrides``, and tell
    the warnings (returned)."""
    from auvform.config import ConfigError
    from auvform.lint import fleet_warnings, simulate_option_warnings
    from auvform.options import OptionError, parse_topology_schedule

    try:
        fleet = _load(str(file), large=True).with_gains(*o.gains)
    except ConfigError as exc:
        _fail(str(exc), o.fmt, exc)
    if fleet.sparse:
        return fleet, []
    overrides, delay_v = o.overrides, o.delay
    try:
        if delay_v is not None:
            overrides["delay_schedule"] = list(delay_v) if isinstance(delay_v, tuple) else delay_v
        if o.topology_schedule is not None:
            names = [tp.name for tp in fleet.topologies]
            ts = parse_topology_schedule(o.topology_schedule, names)
            overrides["topology_schedule"] = [list(x) for x in ts] if isinstance(ts, tuple) else ts
    except OptionError as exc:
        _fail(str(exc), o.fmt, exc)
    warnings = fleet_warnings(fleet) + simulate_option_warnings(
        fleet, o.delay_schedule, o.topology_schedule, delay_v
    )
    _warn(warnings)
    return fleet, warnings


def _run_simulation(
    file: Path, fleet: FleetConfig, o: _SimulateOptions, warnings: list[str], view: Any
) -> Any:
    """Run the fleet through the chosen plant (a bad spec or witness: one line, exit 2), with
    progress on stderr as ``view`` decides (`auvform.report.progress`)."""
    from auvform.config import ConfigError
    from auvform.simulate import simulate as run_simulation
    from auvform.simulate import spec_from_fleet

    try:
        if "witness" in (o.delay_schedule or "", o.topology_schedule or ""):
            o.overrides["witness"] = _witness_for(fleet)
        spec = spec_from_fleet(fleet, **o.overrides)
        if o.plant == "remus100":
            result = _run_remus(fleet, spec, o, warnings, view)
        else:
            with view.phase(f"simulating {spec.runs} run(s)") as handle:
                # the callback runs in the simulation's worker thread, where ticks are silent
                result = run_simulation(
                    fleet, spec, progress=lambda k, total: handle.add("simulation", k, total)
                )
    except ConfigError as exc:
        _fail(str(exc), o.fmt, exc)
    except ValueError as exc:
        _fail(f"{file}: {exc}", o.fmt)
    return result


def _run_remus(
    fleet: FleetConfig, spec: Any, o: _SimulateOptions, warnings: list[str], view: Any
) -> Any:
    """``--plant remus100``: the guided runs (real actuators) or run 0 under the paper's
    linearization (full actuation); the plant's warnings told on stderr."""
    if o.actuation == "real":
        from auvform.plants.bridge import run_guided

        with view.phase(f"simulating {spec.runs} run(s) through the REMUS 100 autopilots"):
            result = run_guided(
                fleet,
                spec,
                o.params,
                substeps=o.substeps,
                lag=o.lag or None,
                scheduler=o.scheduler,
            )
    else:
        from auvform.plants.closed_loop import run_plant

        if spec.runs > 1:
            _say("auvform: warning: --plant remus100 simulates run 0 only")
            warnings.append("--plant remus100 simulates run 0 only")
        with view.phase("simulating through the REMUS 100 plant"):
            result = run_plant(
                fleet,
                spec,
                "remus100",
                o.params,
                saturation=o.saturation,
                lag=o.lag or None,
                substeps=o.substeps,
            )
    for w in result.meta.get("warnings", []):
        _say(f"auvform: warning: {w}")
    return result


def _write_simulation_outputs(
    result: Any,
    fleet: FleetConfig,
    warnings: list[str],
    plot: Path | None,
    save: Path | None,
    fmt: str,
) -> dict[str, Any]:
    """The figures (``--plot``), trajectories (``--save``) and the summary on stdout (returned)."""
    summary: dict[str, Any] = result.summary()
    summary["file"] = fleet.path
    if fleet.delay is not None and fleet.delay.seconds is not None:
        from auvform.report.json import delay_to_dict

        summary["delay"] = delay_to_dict(fleet.delay, fleet.gains.T)  # the samples it became
        _say(f"auvform: {summary['delay']['text']}")
    summary["warnings"] = warnings + [
        w for w in result.meta.get("warnings", []) if w not in warnings
    ]
    if plot is not None:
        written = _simulation_figures(result, fleet, plot)
        summary["figures"] = [str(p) for p in written]
        _say(f"auvform: wrote {len(written)} figures to {plot}")
    if save is not None:
        from auvform.report.writers import save_trajectories

        _write_or_fail(save_trajectories, result, save, "--save")
        _say(f"auvform: wrote {save}")
    with _stdout_guard():
        if fmt == "json":
            import json

            from auvform.report.json import jsonable

            _write_stdout(json.dumps(jsonable(summary), indent=2))
        else:
            from auvform.report.simulation import render_simulation

            render_simulation(summary, _out())
    return summary


def _simulation_figures(result: Any, fleet: FleetConfig, plot: Path) -> list[Path]:
    """Draw the figures into ``plot`` (the certified rate's envelope when certified)."""
    from auvform.plot import plot_actuators, plot_simulation

    rate = None
    if fleet.gains.complete():
        from auvform.certification import CertifyOptions
        from auvform.certification import certify as run_certify

        verdict = run_certify(fleet, CertifyOptions(simulate=False))
        rate = verdict.rate if verdict.verdict == "certified" else None
    try:
        plot.mkdir(exist_ok=True)
        written = plot_simulation(result, plot, rate=rate, title=fleet.name)
        if "_inputs" in result.meta:
            written += plot_actuators(result, plot, title=fleet.name)
        if "_log0" in result.meta:
            from auvform.plants.remus_plot import plot_guidance

            written += plot_guidance(result, plot, title=fleet.name)
    except OSError as exc:
        from auvform.report.outputs import describe_os_error

        _fail(f"--plot: cannot write into {str(plot)!r}: {describe_os_error(exc)}")
    return written


@app.command()
def maneuver(
    vehicle: Annotated[str, typer.Argument(metavar="VEHICLE", help="The vehicle: remus100.")],
    params: Annotated[
        str,
        typer.Option(metavar="prestero|prestero-neutral|fossen", help="Parameter set."),
    ] = "prestero",
    rpm: Annotated[str, typer.Option(metavar="N", help="Propeller shaft speed (rpm).")] = "1500",
    rudder: Annotated[
        str | None, typer.Option(metavar="DEG", help="Rudder step (degrees).")
    ] = None,
    stern_plane: Annotated[
        str | None, typer.Option(metavar="DEG", help="Stern-plane step (degrees).")
    ] = None,
    duration: Annotated[str, typer.Option(metavar="S", help="Seconds after the step.")] = "60",
    format: TextJsonFormat = "text",
) -> None:
    """A rudder or stern-plane step from steady running: speed, yaw rate, turning radius, pitch.

    Exit codes: 0 the manoeuvre ran; 2 invalid option.

    Example: auvform maneuver remus100 --params fossen --rpm 1525 --rudder 10
    """
    import json

    from auvform.options import OptionError, parse_choice, parse_number

    fmt = _format(format, FORMATS_TEXT_JSON)
    try:
        parse_choice(vehicle, "VEHICLE", ("remus100",))
        params_v = parse_choice(params, "--params", ("prestero", "prestero-neutral", "fossen"))
        rpm_v = parse_number(rpm, "--rpm", hi=5000.0)
        dur_v = parse_number(duration, "--duration", lo=1.0, lo_inclusive=True, hi=3600.0)
        rud = None if rudder is None else parse_number(rudder, "--rudder", lo=-90.0, hi=90.0)
        sp = (
            None
            if stern_plane is None
            else parse_number(stern_plane, "--stern-plane", lo=-90.0, hi=90.0)
        )
        if (rud is None) == (sp is None):
            raise OptionError("--rudder/--stern-plane", "give exactly one of them")
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    from auvform.plants.maneuver import maneuver as run_maneuver

    assert params_v is not None and rpm_v is not None and dur_v is not None
    try:
        res = run_maneuver(params_v, rpm_v, rud or 0.0, sp or 0.0, duration=dur_v)
    except ValueError as exc:
        _fail(f"maneuver: {exc}", fmt)
    if fmt == "json":
        with _stdout_guard():
            _write_stdout(json.dumps(res.as_dict(), indent=2))
        raise typer.Exit(0)
    step = f"rudder {res.rudder:g}°" if rud is not None else f"stern plane {res.stern_plane:g}°"
    rad = "straight" if res.turning_radius is None else f"{res.turning_radius:.3g} m"
    lines = [f"remus100 ({res.params}), {res.rpm:g} rpm, {step}, {res.duration:g} s"]
    for k, val in (
        ("speed", f"{res.speed:.4g} m/s"),
        ("yaw rate", f"{res.yaw_rate:.4g} °/s"),
        ("turning radius", rad),
        ("pitch", f"{res.pitch:.4g}° (largest {res.max_abs_pitch:.3g}°)"),
        ("depth rate", f"{res.depth_rate:.3g} m/s (positive diving)"),
    ):
        lines.append(f"  {k:<15} {val}")
    if res.stopped:
        lines.append(f"  stopped: {res.stopped}")
    with _stdout_guard():
        _write_stdout("\n".join(lines))
    raise typer.Exit(0)


def _witness_for(fleet: FleetConfig) -> list[Any]:
    from auvform.certification import CertifyOptions
    from auvform.certification import certify as run_certify

    res = run_certify(fleet, CertifyOptions(simulate=False))
    from auvform.report.evidence import witness_steps

    steps = witness_steps(res.witness)
    if steps is None:
        raise ValueError(f"no switching or delay witness to replay (verdict: {res.verdict})")
    return steps


# --------------------------------------------------------------------------- sweep


def _default_fleet() -> Path:
    from importlib.resources import files

    return Path(str(files("auvform") / "data" / "paper-alterable.yaml"))


@app.command()
def sweep(
    file: Annotated[
        Path | None,
        typer.Argument(
            help="Fleet file (default: the paper's alterable topology of Examples 2–3)."
        ),
    ] = None,
    alpha: GridAxisOption = None,
    beta: GridAxisOption = None,
    T: Annotated[
        str | None, typer.Option("--T", help="START:STOP:NUM (inclusive) or a value.")
    ] = None,
    delay: Annotated[
        str | None, typer.Option(help="MIN:MAX samples (overrides the file), or 'none'.")
    ] = None,
    varying: Annotated[
        bool | None, typer.Option("--varying/--constant", help="Time-varying or constant delay.")
    ] = None,
    format: TextJsonFormat = "text",
    out_file: Annotated[
        Path | None, typer.Option("--out", help="Write the grid to FILE.csv or FILE.npz.")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Draw the feasible region to FILE.png, .svg or .pdf.")
    ] = None,
    top: Annotated[
        str, typer.Option(metavar="K", help="Certify up to this many best points (1–100).")
    ] = "5",
    margin: Annotated[
        str, typer.Option(metavar="M", help="Rank only points with ρ ≤ 1 − M (0–0.5).")
    ] = "0",
    certify_best: Annotated[
        bool, typer.Option("--certify/--no-certify", help="Certify the best points.")
    ] = True,
    budget: Annotated[
        str,
        typer.Option(
            metavar="N", help="SDP solves allowed for certifying candidates (work, not seconds)."
        ),
    ] = "40",
    time_limit: Annotated[
        str | None,
        typer.Option(
            metavar="S",
            help="Optional wall-clock limit (s) for certifying; its expiry is reported.",
        ),
    ] = None,
    quiet: SimulateQuietOption = False,
    progress: ProgressOption = None,
) -> None:
    """Sweep (α, β, T): the exact feasible region, the paper's region, and the best certified gains.

    Exit codes: 0 a certified best point was found, or certification is off (--no-certify);
    1 no point could be certified; 2 invalid file or option, or an output that cannot be written.

    Example: auvform sweep --delay 1:4
    """
    fmt, top_v, margin_v, budget, delay_v = _parse_sweep_options(
        format, top, margin, (budget, time_limit), delay, out_file, plot
    )
    t_start = time.perf_counter()
    fleet, grid, about = _sweep_fleet_and_grid(file, fmt, (alpha, beta, T), delay, delay_v, varying)
    if fleet.sparse:  # a large fleet: the grid on the sparse enclosure (auvform.large)
        from auvform.report.large import large_sweep

        if fleet.delay is not None or out_file is not None or plot is not None:
            _fail("a large fleet is swept without delay (--delay none), without --out/--plot", fmt)
        try:
            with _stdout_guard():
                code = large_sweep(
                    fleet, (grid.alpha, grid.beta, grid.T), top_v, fmt, _out(), _write_stdout
                )
        except ValueError as exc:
            _fail(str(exc), fmt)
        raise typer.Exit(code)
    view = _progress_view(quiet, progress)
    result = _run_sweep(fleet, grid, top_v, margin_v, view, out_file or plot)
    from auvform.tuning import sweep_document

    with view.phase("certifying the best points" if certify_best else "ranking the points"):
        doc = sweep_document(fleet, result, top_v, certify_best, budget)
    if about is not None:  # the delay was given in seconds: say what it became
        doc["delay"] = about
    _warn(doc["warnings"])
    _write_sweep_outputs(result, fleet, doc, out_file, plot)
    doc["process_seconds"] = time.perf_counter() - t_start
    _print_sweep(doc, fmt)
    if not certify_best:
        raise typer.Exit(0)
    best = doc["best"]
    raise typer.Exit(0 if best and best.get("verdict") == "certified" else 1)


def _print_sweep(doc: dict[str, Any], fmt: str) -> None:
    """The sweep document on stdout: indented JSON or the text report."""
    with _stdout_guard():
        if fmt == "json":
            import json

            from auvform.report.json import jsonable

            _write_stdout(json.dumps(jsonable(doc), indent=2))
        else:
            from auvform.report.sweep import render_sweep

            render_sweep(doc, _out())


def _parse_sweep_options(
    format: str,
    top: str,
    margin: str,
    budget_texts: tuple[str, str | None],
    delay: str | None,
    out_file: Path | None,
    plot: Path | None,
) -> tuple[str, int, float, Any, tuple[int, int] | None]:
    """``sweep``'s options checked (one line and exit 2 on a bad one): the format, top, margin,
    the certifying budget and the delay range."""
    from auvform.options import OptionError, parse_delay_range, parse_integer, parse_number

    budget, time_limit = budget_texts
    fmt = _format(format, FORMATS_TEXT_JSON)
    try:
        top_v = parse_integer(top, "--top", lo=1, hi=100)
        margin_v = parse_number(margin, "--margin", hi=0.5, lo_inclusive=True)
        budget_v = parse_integer(budget, "--budget", lo=1, hi=100_000)
        limit_v = None if time_limit is None else parse_number(time_limit, "--time-limit")
        delay_v = None if delay is None else parse_delay_range(delay)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    assert top_v is not None and margin_v is not None and budget_v is not None
    _check_output(out_file, "--out", (".csv", ".npz"))
    _check_output(plot, "--plot", (".png", ".svg", ".pdf"))
    from auvform.sweep import CertifyBudget

    return fmt, top_v, margin_v, CertifyBudget(solves=budget_v, time_limit=limit_v), delay_v


def _sweep_fleet_and_grid(
    file: Path | None,
    fmt: str,
    axes: tuple[str | None, str | None, str | None],
    delay: str | None,
    delay_v: tuple[int, int] | None,
    varying: bool | None,
) -> tuple[FleetConfig, Any, dict[str, Any] | None]:
    """The fleet with the delay overrides, the (α, β, T) grid (defaults by delay), and for a
    delay given in seconds what it became (`_sweep_delay_in_samples`)."""
    import numpy as np

    from auvform.config import ConfigError, Delay
    from auvform.report.json import tidy_decimal
    from auvform.sweep import Grid, parse_range

    path = file if file is not None else _default_fleet()
    try:
        fleet = _load(str(path), large=True)
    except ConfigError as exc:
        _fail(str(exc), fmt, exc)
    d = fleet.delay
    if delay is not None:
        d = None if delay_v is None else Delay(*delay_v, True if varying is None else varying)
    if d is not None and varying is not None:
        d = replace(d, varying=varying)
    fleet = fleet.with_delay(d)
    defaults = (
        ("0.01:1:100", "0.01:2:100", "0.05:0.5:100")
        if d is None
        else ("0.01:0.5:40", "0.05:2:40", "0.1:0.5:3")
    )

    def axis(text: str, name: str) -> Any:
        # the intended decimals (0.3, not linspace's 0.30000000000000004): these are what is
        # certified and reported
        return np.array([tidy_decimal(float(v)) for v in parse_range(text, name)])

    alpha, beta, T = axes
    try:
        grid = Grid(
            axis(alpha or defaults[0], "alpha"),
            axis(beta or defaults[1], "beta"),
            axis(T or defaults[2], "T"),
        )
    except ValueError as exc:
        _fail(str(exc), fmt)
    if grid.points > 10**9:
        _fail(f"grid of {grid.points} points is too large (at most 10^9)", fmt)
    about = None
    if fleet.delay is not None and fleet.delay.seconds is not None:
        fleet, about = _sweep_delay_in_samples(fleet, grid, fmt)
        d = fleet.delay
    from auvform.sweep import MAX_SWEEP_WORK, grid_work

    work = grid_work(fleet, grid.points, d)
    if work > MAX_SWEEP_WORK:
        _fail(
            f"--alpha/--beta/--T/--delay: the sweep of {grid.points} points would cost "
            f"{work:.1e} work units (at most {MAX_SWEEP_WORK:.1e}): use fewer grid points "
            "or a smaller delay range",
            fmt,
        )
    return fleet, grid, about


def _sweep_delay_in_samples(
    fleet: FleetConfig, grid: Any, fmt: str
) -> tuple[FleetConfig, dict[str, Any]]:
    """A delay given in seconds is a different sample range at each T (`Delay.from_seconds`),
    and the sweep computes one sample range for the whole grid: with one T it is derived at
    that T (and said on stderr and in the JSON ``delay``); with several, the sweep refuses."""
    from auvform.config import ConfigError, Delay
    from auvform.report.json import delay_to_dict

    d = fleet.delay
    assert d is not None and d.seconds is not None
    periods = sorted({float(t) for t in grid.T})
    if len(periods) != 1:
        _fail(
            f"{fleet.path}: the delay is given in seconds ({d.describe(None)} at the file's T), "
            f"which is a different sample range at each T of the grid "
            f"({', '.join(f'{t:g}' for t in periods)} s): sweep one T at a time (--T "
            f"{periods[0]:g}) or give --delay MIN:MAX in samples",
            fmt,
        )
    at = Delay.from_seconds(*d.seconds, periods[0], d.varying)
    try:
        fleet = fleet.with_delay(replace(at, seconds=None), source="--T")
    except ConfigError as exc:
        _fail(f"{exc} (the delay {at.describe(periods[0])})", fmt, exc)
    about = delay_to_dict(at, periods[0])
    _say(f"auvform: {about['text']}")
    return fleet, about


def _run_sweep(
    fleet: FleetConfig, grid: Any, top: int, margin: float, view: Any, outputs: Any
) -> Any:
    """The exact sweep over ``grid``, with its progress as ``view`` decides; the ρ arrays only
    when ``outputs`` (--out, --plot) need them or the row kernel cannot replace them."""
    from auvform.sweep import sweep as run_sweep

    with view.phase(f"sweeping {grid.points} points") as handle:
        return run_sweep(
            fleet,
            grid,
            top=max(top, 200),
            margin=margin,
            progress=lambda k, _n: handle.add("sweep", k, grid.points),
            arrays_needed=bool(outputs),
        )


def _write_sweep_outputs(
    result: Any, fleet: FleetConfig, doc: dict[str, Any], out_file: Path | None, plot: Path | None
) -> None:
    """The grid (``--out``) and the feasible-region figure (``--plot``)."""
    if out_file is not None:
        from auvform.report.writers import write_grid

        _write_or_fail(write_grid, result, out_file, "--out")
        _say(f"auvform: wrote {out_file}")
    if plot is not None:
        from auvform.plot import plot_sweep

        try:
            plot_sweep(
                result, plot, best=doc["best"], paper=doc.get("file_gains"), title=fleet.name
            )
        except OSError as exc:
            from auvform.report.outputs import describe_os_error

            _fail(f"--plot: cannot write {str(plot)!r}: {describe_os_error(exc)}")
        _say(f"auvform: wrote {plot}")


# --------------------------------------------------------------------------- margins


@app.command()
def margins(
    file: Annotated[Path, typer.Argument(help="A fleet file with gains.")],
    alpha: AlphaOption = None,
    beta: BetaOption = None,
    T: PeriodOption = None,
    format: TextJsonFormat = "text",
    steps: Annotated[
        str, typer.Option(metavar="N", help="Bisection steps per gain margin (0–20).")
    ] = "5",
    max_delay: Annotated[
        str, typer.Option(metavar="D", help="Largest d_max tried for the delay margins (0–50).")
    ] = "8",
    quiet: SimulateQuietOption = False,
    progress: ProgressOption = None,
) -> None:
    """Margins of the file's gains: the largest delay still certified, and the gain box.

    Each margin is a certified statement: certify (without simulation) holds at every point
    tested and at the corners named; the output says what is and is not proven.

    Exit codes: 0 the file's own gains are certified; 1 they are not (no margin); 2 invalid
    file or option.

    Example: auvform margins configs/paper-example-3.yaml
    """
    from auvform.options import OptionError, parse_integer

    fmt = _format(format, FORMATS_TEXT_JSON)
    a, b, t = _gains(alpha, beta, T, fmt)
    try:
        steps_v = parse_integer(steps, "--steps", lo=0, hi=20)
        max_delay_v = parse_integer(max_delay, "--max-delay", lo=0, hi=50)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    assert steps_v is not None and max_delay_v is not None
    from auvform.config import ConfigError
    from auvform.margins import margins as run_margins

    try:
        fleet, held = _margins_fleet(_load(str(file)).with_gains(a, b, t))
        with _progress_view(quiet, progress).phase(f"bisecting the margins of {file}"):
            m = run_margins(fleet, steps=steps_v, max_delay=max_delay_v)
    except ConfigError as exc:
        _fail(str(exc), fmt, exc)
    except ValueError as exc:
        _fail(str(exc), fmt)
    with _stdout_guard():
        if fmt == "json":
            import json

            from auvform.report.json import jsonable
            from auvform.report.margins import margins_to_dict

            doc = margins_to_dict(m)
            if held is not None:
                doc["delay_in_seconds"] = held
            _write_stdout(json.dumps(jsonable(doc), indent=2))
        else:
            from auvform.report.margins import render_margins

            render_margins(m, _out(), [held["note"]] if held is not None else [])
    raise typer.Exit(0 if m.verdict == "certified" else 1)


def _margins_fleet(fleet: FleetConfig) -> tuple[FleetConfig, dict[str, Any] | None]:
    """The fleet whose margins are searched. A delay given in seconds is held at the samples
    it is at the fleet's T for every point tested: the margins search T down to a tenth of
    it, where the seconds would be ten times the samples (past 50, or a slow lifted loop),
    so the T margin is stated for the samples, and said so (stderr, text, JSON)."""
    d = fleet.delay
    if d is None or d.seconds is None:
        return fleet, None
    from auvform.report.json import delay_to_dict

    held = delay_to_dict(d, fleet.gains.T)
    held["note"] = (
        f"{held['text']}: the margins hold it at {d.min}..{d.max} samples at every point "
        "tested (the T margin scales the delay in seconds with T)"
    )
    _say(f"auvform: {held['note']}")
    return fleet.with_delay(replace(d, seconds=None)), held


# --------------------------------------------------------------------------- verify


@app.command()
def verify(
    certificate: Annotated[
        Path, typer.Argument(metavar="CERT", help="A certificate file (*.cert.json).")
    ],
    fleet_file: Annotated[
        Path | None,
        typer.Argument(
            metavar="FLEET",
            help="The fleet file to check it against (default: the fleet data inside it).",
        ),
    ] = None,
    ignore_hash: Annotated[
        bool,
        typer.Option(
            "--ignore-hash",
            help="Check the mathematics against FLEET even if its hash differs.",
        ),
    ] = False,
    format: TextJsonFormat = "text",
) -> None:
    """Re-check a certificate independently of the solver, in exact rational arithmetic.

    Exit codes: 0 verified; 1 not verified (which mode, by how much); 2 invalid input.

    Example: auvform verify certs/paper-example-3.cert.json configs/paper-example-3.yaml
    """
    fmt = _format(format, FORMATS_TEXT_JSON)
    import json

    from auvform.certificate import CertificateError, fleet_data, read
    from auvform.config import ConfigError
    from auvform.verify import result_document, result_lines, verify_certificate

    t0 = time.perf_counter()
    try:
        cert = read(certificate)
        data = None
        if fleet_file is not None:
            fleet = _load(str(fleet_file))
            try:
                data = fleet_data(fleet)
            except ValueError as exc:
                raise ConfigError(fleet.path, fleet.line_of("gains"), "gains", str(exc)) from None
    except (CertificateError, ConfigError) as exc:
        _fail(str(exc), fmt, exc)
    try:
        vr = verify_certificate(cert, data, check_hash=not ignore_hash)
    except Exception as exc:  # a bug: never verified, never a traceback
        _say(f"auvform: internal error (please report): {type(exc).__name__}: {exc}")
        raise typer.Exit(1) from None
    seconds = time.perf_counter() - t0

    def safe(text: str) -> str:  # names come from the file: no control characters on a terminal
        return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)

    with _stdout_guard():
        if fmt == "json":
            doc = {
                "certificate": str(certificate),
                "fleet": None if fleet_file is None else str(fleet_file),
                **result_document(vr),
                "seconds": round(seconds, 4),
            }
            _write_stdout(json.dumps(doc, indent=2))
        else:
            out = _out()
            head = "[bold green]VERIFIED[/]" if vr.verified else "[bold red]NOT VERIFIED[/]"
            against = "its own fleet data" if fleet_file is None else str(fleet_file)
            out.print(f"{head}  ", end="")
            out.print(
                ("(a rejection)  " if vr.verdict == "rejected" else "")
                + f"{safe(str(certificate))} against {safe(against)}",
                markup=False,
                soft_wrap=True,
            )
            for line in result_lines(vr):
                out.print(f"  {safe(line)}", markup=False, soft_wrap=True)
    _say(f"verified in {seconds:.3f} s ({vr.method})" if vr.verified else "not verified")
    raise typer.Exit(0 if vr.verified else 1)
