"""`auvform margins`: the certified delay and gain margins of a fleet file's gains."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from auvform.cli.common import (
    FORMATS_TEXT_JSON,
    AlphaOption,
    BetaOption,
    EffortOption,
    PeriodOption,
    ProgressOption,
    SimulateQuietOption,
    TextJsonFormat,
    _check_plot_dir,
    _effort,
    _fail,
    _format,
    _gains,
    _load,
    _out,
    _progress_view,
    _say,
    _say_figures,
    _stdout_guard,
    _write_or_fail,
    _write_stdout,
    app,
)

if TYPE_CHECKING:
    from auvform.config import FleetConfig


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
    plot: Annotated[
        Path | None,
        typer.Option(
            metavar="DIR",
            help="Draw the margins into this folder (margins.png and margins.svg: the delay "
            "bars and the gain box with every point tested; created, not its parents).",
        ),
    ] = None,
    effort: EffortOption = "1",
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
    from auvform.options import OptionError, parse_margins_options

    fmt = _format(format, FORMATS_TEXT_JSON)
    a, b, t = _gains(alpha, beta, T, fmt)
    try:
        steps_v, max_delay_v = parse_margins_options(steps, max_delay)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    _check_plot_dir(plot)
    from auvform.config import ConfigError
    from auvform.effort import effort as effort_block
    from auvform.margins import margins as run_margins

    factor = _effort(effort, fmt)

    try:
        fleet, held = _margins_fleet(_load(str(file)).with_gains(a, b, t))
        with _progress_view(quiet, progress).phase(f"bisecting the margins of {file}"):
            with effort_block(factor):  # every certify call's budgets times --effort
                m = run_margins(fleet, steps=steps_v, max_delay=max_delay_v)
    except ConfigError as exc:
        _fail(str(exc), fmt, exc)
    except ValueError as exc:
        _fail(str(exc), fmt)
    if plot is not None:
        from auvform.plot import plot_margins

        _say_figures(_write_or_fail(plot_margins, m, plot, held is not None), plot)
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
