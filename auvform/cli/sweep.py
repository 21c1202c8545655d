"""`auvform sweep`: the (α, β, T) grid, the exact and the paper's feasible regions, and the
best certified gains.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from auvform.cli.common import (
    FORMATS_TEXT_JSON,
    EffortOption,
    GridAxisOption,
    ProgressOption,
    SimulateQuietOption,
    TextJsonFormat,
    TimingsOption,
    _check_output,
    _check_plot_dir,
    _effort,
    _fail,
    _format,
    _load,
    _out,
    _progress_view,
    _say,
    _say_figures,
    _stdout_guard,
    _unsupported,
    _warn,
    _write_or_fail,
    _write_stdout,
    app,
)

if TYPE_CHECKING:
    from auvform.config import FleetConfig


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
        Path | None,
        typer.Option(
            metavar="DIR",
            help="Draw the feasible region into this folder (region.png and region.svg; the "
            "folder is created, not its parents).",
        ),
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
            metavar="N",
            help="SDP (or structured-solver) solves allowed for certifying candidates, times "
            "--effort (work, not seconds).",
        ),
    ] = "40",
    time_limit: Annotated[
        str | None,
        typer.Option(
            metavar="S",
            help="Optional wall-clock limit (s) for certifying; its expiry is reported.",
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            metavar="ADDRESS",
            help="Dask distributed scheduler (tcp://HOST:PORT): certify candidates there "
            "(needs the 'cluster' extra); the result is the same as locally.",
        ),
    ] = None,
    effort: EffortOption = "1",
    quiet: SimulateQuietOption = False,
    progress: ProgressOption = None,
    timings: TimingsOption = False,
) -> None:
    """Sweep (α, β, T): the exact feasible region, the paper's region, and the best certified gains.

    Exit codes: 0 a certified best point was found, or certification is off (--no-certify);
    1 no point could be certified, or what a large fleet's sweep does not do (delay, --out,
    --plot: "not supported"); 2 invalid file or option, or an output that cannot be written.

    Example: auvform sweep --delay 1:4
    """
    fmt, top_v, margin_v, budget, delay_v = _parse_sweep_options(
        format, top, margin, (budget, time_limit), delay, out_file, plot
    )
    from auvform.effort import effort as effort_block

    factor = _effort(effort, fmt)  # every budget times --effort: the grid's, certifying's
    if scheduler is not None:
        from auvform.cluster import ClusterError, parse_address

        try:  # told now, even where the search then runs here (the switched search)
            parse_address(scheduler)
            from auvform.cluster import connect

            connect(scheduler).close()
        except ClusterError as exc:
            _fail(str(exc), fmt)
    t_start = time.perf_counter()
    with effort_block(factor):
        fleet, grid, about = _sweep_fleet_and_grid(
            file, fmt, (alpha, beta, T), delay, delay_v, varying
        )
    if fleet.sparse:  # a large fleet: the grid on the sparse enclosure (auvform.large)
        from auvform.report.large import large_sweep

        if fleet.delay is not None or out_file is not None or plot is not None:
            _unsupported(
                "a large fleet is swept on its enclosure, without delay (--delay none) and "
                'without --out/--plot (docs/large.md "Commands")',
                fmt,
            )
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
        from auvform.cluster import ClusterError

        try:
            with effort_block(factor):
                doc = sweep_document(fleet, result, top_v, certify_best, budget, scheduler)
        except ClusterError as exc:
            _fail(str(exc), fmt)
    if about is not None:  # the delay was given in seconds: say what it became
        doc["delay"] = about
    _warn(doc["warnings"])
    _write_sweep_outputs(result, fleet, doc, out_file, plot)
    if timings:  # wall-clock times only when asked: identical input, identical output
        doc["timings"] = {
            "grid_seconds": result.seconds,
            "microseconds_per_point": 1e6 * result.seconds / max(1, result.points),
            "process_seconds": time.perf_counter() - t_start,
        }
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
    from auvform.options import OptionError, parse_sweep_options

    budget, time_limit = budget_texts
    fmt = _format(format, FORMATS_TEXT_JSON)
    try:
        top_v, margin_v, budget_v, limit_v, delay_v = parse_sweep_options(
            top, margin, budget, time_limit, delay
        )
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    _check_output(out_file, "--out", (".csv", ".npz"))
    _check_plot_dir(plot)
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
        fleet = _load(str(path))
    except ConfigError as exc:
        _fail(str(exc), fmt, exc)
    d = fleet.delay
    if delay is not None:
        d = None if delay_v is None else Delay(*delay_v, True if varying is None else varying)
    if d is not None and varying is not None:
        d = replace(d, varying=varying)
    try:
        fleet = fleet.with_delay(d)
    except ConfigError as exc:  # the --delay override did not fit this fleet: one line
        _fail(str(exc), fmt, exc)
    defaults = (
        ("0.01:1:100", "0.01:2:100", "0.05:0.5:100")
        if d is None
        else ("0.01:0.5:40", "0.05:2:40", "0.1:0.5:3")
    )
    if d is not None and d.seconds is not None and fleet.gains.T is not None:
        # a delay in seconds is one sample range per T: the file's own T by default
        defaults = (defaults[0], defaults[1], repr(float(fleet.gains.T)))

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
    from auvform.effort import advice, scaled
    from auvform.sweep import MAX_SWEEP_WORK, grid_work

    work = grid_work(fleet, grid.points, d)
    if work > scaled(MAX_SWEEP_WORK):
        _fail(
            f"--alpha/--beta/--T/--delay: the sweep of {grid.points} points would cost "
            f"{work:.1e} work units (at most {scaled(MAX_SWEEP_WORK):.1e}): use fewer grid "
            f"points or a smaller delay range; it {advice(work, MAX_SWEEP_WORK)}",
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
        own = fleet.gains.T if fleet.gains.T is not None else periods[0]
        _fail(
            f"{fleet.path}: the delay is given in seconds ({d.describe(None)} at the file's T), "
            f"which is a different sample range at each T of the grid "
            f"({', '.join(f'{t:g}' for t in periods)} s): sweep one T at a time (--T "
            f"{own:g}, the file's) or give --delay MIN:MAX in samples",
            fmt,
        )
    at = Delay.from_seconds(*d.seconds, periods[0], d.varying, d.max_increase)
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

        written = _write_or_fail(
            plot_sweep, result, plot, doc["best"], doc.get("file_gains"), fleet.name
        )
        _say_figures(written, plot)
