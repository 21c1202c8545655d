"""`auvform certify`: the gate over fleet files, streaming each verdict, with the
certificate store (``--certificates``) and ``--save-certificate``.
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from auvform.cli.common import (
    FORMATS_ALL,
    AlphaOption,
    BetaOption,
    EffortOption,
    PeriodOption,
    ProgressOption,
    QuietOption,
    TimingsOption,
    _check_output,
    _effort,
    _fail,
    _format,
    _gains,
    _load,
    _out,
    _progress_view,
    _say,
    _stdout_guard,
    _warn,
    app,
)

if TYPE_CHECKING:
    from auvform.config import FleetConfig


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
        Path | None,
        typer.Option(
            "--output",
            "-o",
            metavar="FILE",
            help="Write the report to FILE: .txt or .log (text, or github with -f github), "
            ".json or .xml (JUnit); the suffix chooses the format.",
        ),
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
    effort: EffortOption = "1",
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
            help="Folder of stored certificates DIR/<stem>.cert.json (created if missing, not "
            "its parents): reuse each one that still verifies against its file, solve (and "
            "store) the others.",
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
    cache: Annotated[
        Path | None,
        typer.Option(
            "--cache",
            metavar="DIR",
            help="Opt-in cache of Lyapunov functions by fleet structure: try the function of "
            "a fleet like this one (verified anew) before any SDP, and keep the new ones.",
        ),
    ] = None,
    jobs: Annotated[
        str,
        typer.Option(
            metavar="N",
            help="Certify the files in N local worker processes (or 'auto'); the output is "
            "the same as with 1, in the same order.",
        ),
    ] = "1",
    scheduler: Annotated[
        str | None,
        typer.Option(
            metavar="ADDRESS",
            help="Dask distributed scheduler (tcp://HOST:PORT): certify the files there, one "
            "task per file (needs the 'cluster' extra); the output is the same as locally.",
        ),
    ] = None,
    quiet: QuietOption = False,
    progress: ProgressOption = None,
    timings: TimingsOption = False,
    plant: Annotated[
        str | None,
        typer.Option(
            metavar="remus100",
            help="Require the vehicle run too: a certified fleet must hold formation on REMUS "
            "100 vehicles in every segment of its path, else it is inconclusive (as a file's "
            "vehicle: section asks).",
        ),
    ] = None,
    params: Annotated[
        str | None,
        typer.Option(
            metavar="prestero|prestero-neutral|fossen",
            help="The vehicle's parameter set (with --plant or a vehicle: section).",
        ),
    ] = None,
) -> None:
    """Certify that each fleet holds formation: certified, rejected (with a witness) or inconclusive.

    Each file's result is printed as soon as it is decided, in the order given. With --plant
    remus100 (or a file's vehicle: section) a certified fleet is also flown on the vehicle and
    stays certified only if the formation holds in every segment of the leader's path.

    Exit codes: 0 every file certified; 1 some file rejected or inconclusive (a required vehicle
    run that broke the formation included); 2 some file invalid, a bad option, or an output that
    cannot be written.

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
    opts = CertifyOptions(
        simulate=simulate, search_depth=depth, product_work=work, effort=_effort(effort, fmt)
    )
    workers = _check_workers(jobs, scheduler, certificates, fmt)
    if cache is not None and (scheduler is not None or (cache.exists() and not cache.is_dir())):
        _fail(f"--cache: {str(cache)!r} must be a local folder (and not with --scheduler)", fmt)
    vehicle = _vehicle_options(plant, params, fmt)
    results, fleets = _certify_files(
        files,
        fmt,
        gains,
        opts,
        output,
        (certificates, cache),
        _progress_view(quiet, progress),
        workers,
        timings,
        vehicle,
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
    from auvform.options import OptionError, parse_certify_search

    alpha, beta, T = gain_texts
    search_depth, product_work = search
    output, save_certificate, certificates = outputs

    given = _format(format, FORMATS_ALL) if format is not None else None
    _check_output(output, "--output")  # a folder, device, FIFO or missing parent first
    if output is not None:  # the suffix of -o chooses the format (auvform.report.outputs)
        from auvform.report.outputs import OutputError, report_format

        try:
            given = report_format(output, "--output", given)
        except OutputError as exc:
            _fail(str(exc), given)
    fmt = given or ("github" if os.environ.get("GITHUB_ACTIONS") == "true" else "text")
    gains = _gains(alpha, beta, T, fmt)
    try:
        depth, work = parse_certify_search(search_depth, product_work)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    _check_output(save_certificate, "--save-certificate", (".npz", ".json"))
    if certificates is not None:
        from auvform.report.outputs import OutputError, check_dir_target

        try:
            check_dir_target(certificates, "--certificates")
        except OutputError as exc:
            _fail(str(exc), fmt)
    if certificates is not None and (alpha, beta, T) != (None, None, None):
        _fail(
            "--certificates cannot be combined with --alpha/--beta/--T (the store is keyed by file)",
            fmt,
        )
    files = expand_paths(paths, exclude or ())
    if not files:
        _fail("no *.yaml or *.yml files found in " + ", ".join(map(str, paths)), fmt)
    if _json_certificate(save_certificate) and len(files) != 1:
        _fail("--save-certificate FILE.json takes one fleet file; use --certificates DIR", fmt)
    return fmt, gains, depth, work, files


def _check_workers(
    jobs: str, scheduler: str | None, certificates: Path | None, fmt: str
) -> tuple[int, str | None]:
    """``--jobs`` and ``--scheduler`` checked (one line and exit 2): (jobs, scheduler)."""
    from auvform.cluster import ClusterError, cpu_jobs, parse_address

    try:
        n = cpu_jobs(jobs)
        if scheduler is not None:
            parse_address(scheduler)
    except ClusterError as exc:
        _fail(str(exc), fmt)
    if scheduler is not None and n > 1:
        _fail("--jobs and --scheduler exclude each other (the cluster has its own workers)", fmt)
    if scheduler is not None and certificates is not None:
        _fail(
            "--scheduler cannot be combined with --certificates (the store is a local folder)", fmt
        )
    return n, scheduler


def _vehicle_options(
    plant: str | None, params: str | None, fmt: str
) -> tuple[str | None, str | None]:
    """``--plant`` (remus100) and ``--params`` of the required vehicle run, checked."""
    from auvform.options import REMUS_PARAMS, OptionError, parse_choice

    try:
        p = None if plant is None else parse_choice(plant, "--plant", ("remus100",))
        q = None if params is None else parse_choice(params, "--params", REMUS_PARAMS)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    return p, q


def _json_certificate(save_certificate: Path | None) -> bool:
    """Whether ``--save-certificate`` names a ``.json`` certificate (not a ``.npz`` dump)."""
    return save_certificate is not None and save_certificate.suffix.lower() == ".json"


def _certify_files(
    files: list[str],
    fmt: str,
    gains: tuple[Any, Any, Any],
    opts: Any,
    output: Path | None,
    stores: tuple[Path | None, Path | None],
    bar: Any,
    workers: tuple[int, str | None] = (1, None),
    timings: bool = False,
    vehicle: tuple[str | None, str | None] = (None, None),
) -> tuple[list[Any], dict[int, FleetConfig]]:
    """Certify each file in order, streaming each result as it is decided: the results, and the
    fleets by result index (for ``--save-certificate FILE.json``). With ``workers`` (``--jobs``,
    ``--scheduler``) the files are certified in parallel (`auvform.cluster.ordered_map`) and
    still streamed in input order, with the same stderr lines: each file's result depends only
    on the file and the options."""
    import io

    from auvform.cluster import ClusterError, ordered_map

    # the -o file (checked before the work) is written atomically once every file is done
    sink = io.StringIO() if output is not None else None
    stream = _ResultStream(fmt, sink, output)
    stream.timings = timings
    certificates, cache = stores
    if certificates is not None:
        stream.certificate_status = []
    results: list[Any] = []
    seconds: list[float] = []
    warnings: list[str] = []
    fleets: dict[int, FleetConfig] = {}  # result index -> fleet, for --save-certificate FILE.json
    jobs, scheduler = workers
    shared = (gains, opts, certificates, cache, vehicle)
    parallel = jobs > 1 or scheduler is not None
    with _stdout_guard():
        t0 = time.perf_counter()
        with contextlib.ExitStack() as phase:
            if parallel:
                how = f"on {scheduler}" if scheduler is not None else f"in {jobs} processes"
                phase.enter_context(bar.phase(f"certifying {len(files)} files {how}"))
            done = ordered_map(
                certify_file, list(enumerate(files)), shared, jobs=jobs, scheduler=scheduler
            )
            i = 0
            while True:
                if not parallel:
                    t0 = time.perf_counter()
                    if i < len(files):
                        phase.enter_context(
                            bar.phase(f"certifying {files[i]} ({i + 1}/{len(files)})")
                        )
                try:
                    r, status, fleet, w, said = next(done)
                except StopIteration:
                    break
                except ClusterError as exc:
                    _fail(str(exc), fmt)
                finally:
                    if not parallel:
                        phase.close()
                i += 1
                seconds.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                stream.warn(w)  # on stderr, or ::warning annotations
                warnings += w
                for line in said:
                    _say(line)
                if fleet is not None:
                    fleets[i - 1] = fleet
                results.append(r)
                if stream.certificate_status is not None:
                    stream.certificate_status.append(status)
                stream.add(r, fleet)
        stream.finish(results, seconds, warnings)
    return results, fleets


def certify_file(
    shared: tuple[
        tuple[Any, Any, Any], Any, Path | None, Path | None, tuple[str | None, str | None]
    ],
    item: tuple[int, str],
) -> tuple[Any, str | None, FleetConfig | None, list[str], list[str]]:
    """One file of the gate as a task (`auvform.cluster.ordered_map`): its result, certificate
    store status, fleet (None for an invalid one), warnings and error lines for
    stderr. An invalid file or an internal error becomes its result, never an exception that
    stops the gate."""
    from auvform.effort import effort

    gains, opts, certificates, cache, vehicle = shared
    index, f = item
    fleets: dict[int, FleetConfig] = {}
    warnings: list[str] = []
    said: list[str] = []
    with effort(opts.effort):  # --effort on every path: large fleets and the store too
        r, status = _certify_one(
            f, index, gains, opts, (certificates, cache), fleets, warnings, said, vehicle
        )
    return r, status, fleets.get(index), warnings, said


def _certify_one(
    f: str,
    index: int,
    gains: tuple[Any, Any, Any],
    opts: Any,
    stores: tuple[Path | None, Path | None],
    fleets: dict[int, FleetConfig],
    warnings: list[str],
    said: list[str],
    vehicle: tuple[str | None, str | None] = (None, None),
) -> tuple[Any, str | None]:
    """One file's result and certificate-store status; an invalid file or an internal error
    becomes its result (its line added to ``said``, for stderr), never an exception that
    stops the gate. A required vehicle run (`auvform.certification.vehicle`) follows a
    certified result."""
    from auvform.certification import certify as run_certify
    from auvform.certification import internal_error_result, invalid_result
    from auvform.config import ConfigError
    from auvform.lint import fleet_warnings

    status: str | None = None
    certificates, cache = stores
    try:
        fleet = _load(f).with_gains(*gains)
        fleets[index] = fleet
        warnings += fleet_warnings(fleet)  # told by the stream (stderr, or ::warning)
        if certificates is not None:
            from auvform.gate import certify_with_store

            outcome = certify_with_store(fleet, certificates, opts)
            r, status = outcome.result, outcome.status
        elif cache is not None:  # the functions of fleets like this one, verified anew
            from dataclasses import replace

            from auvform.certcache import hints, store

            found, why = hints(cache, fleet)
            r = run_certify(fleet, replace(opts, hints=found))
            why = why or store(cache, fleet, r)
            if why:
                said.append(f"auvform: warning: {why}")
        else:
            r = run_certify(fleet, opts)
        from auvform.certification.vehicle import requirement, vehicle_check

        req = requirement(fleet, *vehicle)
        if req is not None:
            r = vehicle_check(fleet, r, req)
    except ConfigError as exc:
        r = invalid_result(exc)
        said.extend(f"auvform: error: {line}" for line in exc.lines())
    except Exception as exc:  # a bug: never certify, never hide it, never stop the gate
        r = internal_error_result(f, exc)
        said.append(f"auvform: internal error (please report): {f}: {type(exc).__name__}: {exc}")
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
    written when every file is done. With -o the report is gathered in ``sink`` and written
    atomically at the end (`auvform.report.outputs.write_text`); a failure to write it is one
    line and exit 2; failures on stdout propagate to `_stdout_guard`.

    ``certificate_status`` (with ``--certificates``): per result "reused", "solved",
    "re-solved" or None (invalid file), written into the JSON document as ``"certificate"``.
    """

    def __init__(self, fmt: str, sink: Any, output: Path | None) -> None:
        self.fmt = fmt
        self.sink = sink
        self.output = output
        self.certificate_status: list[str | None] | None = None
        self.delays: list[dict[str, Any] | None] = []  # delays given in seconds, per result
        self.timings = False  # --timings: wall-clock times in the JSON and JUnit documents
        if fmt == "text" and sink is not None:
            from auvform.cli.common import console_for

            self.console = console_for(sink)
        elif fmt == "text":
            self.console = _out()

    @contextlib.contextmanager
    def _writing(self) -> Iterator[None]:
        yield
        if self.sink is None:
            sys.stdout.flush()

    def _write(self, text: str) -> None:
        fh = self.sink if self.sink is not None else sys.stdout
        if text:
            fh.write(text if text.endswith("\n") else text + "\n")

    def warn(self, warnings: Sequence[str]) -> None:
        """Warnings about the input: ``::warning`` annotations in the github format (where the
        errors go), otherwise lines on stderr."""
        if not warnings:
            return
        if self.fmt != "github":
            _warn(warnings)
            return
        from auvform.report.github import render_warnings

        with self._writing():
            self._write(render_warnings(warnings))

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
                if self.certificate_status is not None or any(self.delays) or self.timings:
                    import json

                    doc = json.loads(text)
                    for entry, status in zip(doc["results"], self.certificate_status or []):
                        entry["certificate"] = status
                    for entry, delay in zip(doc["results"], self.delays):
                        if delay is not None:
                            entry["delay"] = delay
                    if self.timings:  # wall-clock times only when asked (--timings)
                        doc["timings"] = {
                            "files": [
                                {"file": r.file, "seconds": round(t, 4)}
                                for r, t in zip(results, seconds)
                            ],
                            "total_seconds": round(sum(seconds), 4),
                        }
                    text = json.dumps(doc, indent=2, allow_nan=False)
                self._write(text)
            elif self.fmt == "junit":
                from auvform.report.junit import render_junit

                self._write(render_junit(results, seconds if self.timings else None))
        if self.sink is not None and self.output is not None:
            from auvform.report.outputs import OutputError, write_text

            try:
                write_text(self.output, self.sink.getvalue(), "--output")
            except OutputError as exc:
                _fail(str(exc))
