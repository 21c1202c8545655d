"""`auvform maneuver`: fin steps and zig-zags of one vehicle from steady running (a test tank)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from auvform.cli.common import (
    FORMATS_TEXT_JSON,
    TextJsonFormat,
    _fail,
    _format,
    _stdout_guard,
    _write_stdout,
    app,
)

if TYPE_CHECKING:
    pass


@app.command()
def maneuver(
    vehicle: Annotated[str, typer.Argument(metavar="VEHICLE", help="The vehicle: remus100.")],
    params: Annotated[
        str,
        typer.Option(
            metavar="prestero|prestero-neutral|fossen",
            help="Parameter set (default prestero-neutral, as `simulate`'s).",
        ),
    ] = "prestero-neutral",
    rpm: Annotated[str, typer.Option(metavar="N", help="Propeller shaft speed (rpm).")] = "1500",
    rudder: Annotated[
        str | None,
        typer.Option(metavar="DEG", help="Rudder step (degrees; with --zigzag its rudder angle)."),
    ] = None,
    stern_plane: Annotated[
        str | None, typer.Option(metavar="DEG", help="Stern-plane step (degrees).")
    ] = None,
    zigzag: Annotated[
        str | None,
        typer.Option(metavar="DEG", help="A zig-zag with this heading check angle (degrees)."),
    ] = None,
    duration: Annotated[str, typer.Option(metavar="S", help="Seconds after the execute.")] = "60",
    settle: Annotated[
        str, typer.Option(metavar="S", help="Seconds of straight running before it.")
    ] = "60",
    fin_rate: Annotated[
        str | None,
        typer.Option(metavar="DEG/S", help="Fin servo rate limit (default: the set's)."),
    ] = None,
    integrator: Annotated[
        str,
        typer.Option(metavar="euler|rk4", help="euler: Fossen's scheme (the peer's); or RK4."),
    ] = "euler",
    step: Annotated[str, typer.Option(metavar="S", help="Integration step (s).")] = "0.02",
    format: TextJsonFormat = "text",
) -> None:
    """A manoeuvre from steady running: fin steps (rudder, stern planes or both) or a zig-zag.

    Reports the speed, yaw rate, horizontal turning radius, advance, transfer, tactical
    diameter, pitch, roll and depth rate, or the zig-zag's overshoots and period
    (docs/remus.md §1.3).

    Exit codes: 0 the manoeuvre ran; 2 invalid option.

    Example: auvform maneuver remus100 --params fossen --rpm 1525 --rudder 10 --stern-plane 5
    """
    import json

    from auvform.options import OptionError, parse_maneuver_options

    fmt = _format(format, FORMATS_TEXT_JSON)
    try:
        o = parse_maneuver_options(
            vehicle, params, rpm, duration, rudder, stern_plane,
            {"zigzag": zigzag, "settle": settle, "fin_rate": fin_rate,
             "integrator": integrator, "step": step},
        )  # fmt: skip
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
    from auvform.plants.maneuver import maneuver as run_maneuver

    try:
        res = run_maneuver(
            o.params, o.rpm, o.rudder or 0.0, o.stern_plane or 0.0, duration=o.duration,
            settle=o.settle, h=o.step, zigzag=o.zigzag, fin_rate=o.fin_rate,
            integrator=o.integrator,
        )  # fmt: skip
    except ValueError as exc:
        _fail(f"maneuver: {exc}", fmt)
    if fmt == "json":
        with _stdout_guard():
            _write_stdout(json.dumps(res.as_dict(), indent=2))
        raise typer.Exit(0)
    from auvform.report.maneuver import maneuver_lines

    with _stdout_guard():
        _write_stdout("\n".join(maneuver_lines(res.as_dict())))
    raise typer.Exit(0)
