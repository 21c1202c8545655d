"""`auvform simulate`: closed-loop runs of the fleet (double integrator or REMUS 100),
figures, trajectories and the formation metrics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from auvform.cli.common import (
    FORMATS_TEXT_JSON,
    AlphaOption,
    BetaOption,
    FleetFileArgument,
    PeriodOption,
    ProgressOption,
    SimulateQuietOption,
    TextJsonFormat,
    _check_output,
    _check_plot_dir,
    _fail,
    _format,
    _gains,
    _load,
    _out,
    _progress_view,
    _say,
    _say_figures,
    _stdout_guard,
    _warn,
    _write_or_fail,
    _write_stdout,
    app,
)

if TYPE_CHECKING:
    from auvform.config import FleetConfig


# simulate's options, declared once here so the command stays a short list of names
RunsOption = Annotated[
    str | None, typer.Option(metavar="N", help="Monte-Carlo runs (seeded), 1–10000.")
]
PlotDirOption = Annotated[
    Path | None,
    typer.Option(
        metavar="DIR",
        help="Write the figures into this folder (NAME.png and NAME.svg; created, not its "
        "parents).",
    ),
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
        help="Dask distributed scheduler (tcp://HOST:PORT): run the runs there in chunks "
        "(needs the 'cluster' extra); the result is the same as locally.",
    ),
]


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
    one past 10⁸ m DIVERGED. With --plant remus100 the fleet is a nonlinear 6-DOF torpedo AUV:
    by default flown with its real actuators (the consensus law makes each vehicle's reference,
    autopilots track it; docs/remus.md), the report judging every straight and turn of the
    leader's path (segments); with --actuation full under the paper's feedback linearization
    (run 0 only, roll held at zero), where T_v and T_w are virtual thrusters.

    Exit codes: 0 every run converged (stays in the tolerance band to the end, error not
    growing) and, flown with real actuators, held the formation in every segment after
    settling; 1 otherwise; 2 invalid file or option, or an output that cannot be written.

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
    result = _run_simulation(
        file,
        fleet,
        o,
        warnings,
        _progress_view(quiet, progress),
        plot is not None or save is not None,
    )
    summary = _write_simulation_outputs(result, fleet, warnings, plot, save, o.fmt)
    raise typer.Exit(0 if summary["converged"] and summary.get("formation_held", True) else 1)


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
    ignored: tuple[str, ...] = ()  # warnings: options accepted that change nothing here


def _ignored_plant_options(
    plant: str, actuation: str, params: str | None, lag: str | None, substeps: str, saturation: bool
) -> tuple[str, ...]:
    """Every accepted option has an effect or a warning: the REMUS options without the REMUS
    plant, and ``--no-saturation`` with real actuators (the autopilots keep the fins and the
    propeller within their limits; only ``--actuation full`` has limits to drop)."""
    given = [
        flag
        for flag, on in (
            ("--actuation", actuation != "real"),
            ("--params", params is not None),
            ("--lag", lag is not None),
            ("--substeps", substeps != "4"),
            ("--no-saturation", not saturation),
        )
        if on
    ]
    if plant != "remus100":
        return tuple(f"{flag} ignored: it applies to --plant remus100 only" for flag in given)
    if actuation == "real" and not saturation:
        return (
            "--no-saturation has no effect with real actuators: the autopilots keep the fins "
            "and the propeller within their limits (--actuation full has limits to drop)",
        )
    return ()


def _parse_simulate_options(
    format: str,
    gain_texts: tuple[str | None, str | None, str | None],
    spec_texts: tuple[str | None, str | None, str | None, str | None, str | None],
    plant_texts: tuple[str, str, str | None, str | None, str | None, str, bool],
    schedules: tuple[str | None, str | None],
) -> _SimulateOptions:
    """Parse ``simulate``'s options (one line and exit 2 on a bad one)."""
    from auvform.options import OptionError, parse_plant_options, parse_simulation_option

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
        plant_v, actuation_v, params_v, lag_v, substeps_v = parse_plant_options(
            plant, actuation, params, scheduler, lag, substeps
        )
        if path is not None:
            from auvform.paths import PATHS

            overrides["path"] = parse_simulation_option("--path", path, paths=PATHS)
        delay_v = parse_simulation_option("--delay-schedule", delay_schedule)
    except OptionError as exc:
        _fail(str(exc), fmt, exc)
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
        _ignored_plant_options(plant_v, actuation_v, params, lag, substeps, saturation),
    )


def _check_simulate_outputs(plot: Path | None, save: Path | None) -> None:
    """``--plot`` must be a folder that can be created, ``--save`` a writable .npz/.csv."""
    _check_plot_dir(plot)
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
    warnings = (
        fleet_warnings(fleet)
        + simulate_option_warnings(fleet, o.delay_schedule, o.topology_schedule, delay_v)
        + list(o.ignored)
    )
    _warn(warnings)
    return fleet, warnings


def _run_simulation(
    file: Path,
    fleet: FleetConfig,
    o: _SimulateOptions,
    warnings: list[str],
    view: Any,
    angles: bool = True,
) -> Any:
    """Run the fleet through the chosen plant (a bad spec or witness: one line, exit 2), with
    progress on stderr as ``view`` decides (`auvform.report.progress`); run 0's angle channels
    only when ``angles`` (figures and saved trajectories need them, the metrics do not)."""
    from auvform.cluster import ClusterError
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
                    fleet,
                    spec,
                    progress=lambda k, total: handle.add("simulation", k, total),
                    angles=angles,
                    scheduler=o.scheduler,
                )
    except ClusterError as exc:
        _fail(str(exc), o.fmt)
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
                lag=o.lag,  # the fins' lag; 0 is instantaneous fins (None: the vehicle's own)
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
        _say_figures(written, plot)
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
    """Draw the figures into ``plot``, with the certified bound κγᵏ‖z(0)‖ when the gains are
    certified (`auvform.plot.error_bound` says where it holds)."""
    from auvform.plot import plot_actuators, plot_simulation

    bound = None
    if fleet.gains.complete():
        from auvform.certification import CertifyOptions
        from auvform.certification import certify as run_certify

        v = run_certify(fleet, CertifyOptions(simulate=False))
        if v.verdict == "certified" and v.kappa is not None and v.gamma is not None:
            bound = (float(v.kappa), float(v.gamma))
    from auvform.report.outputs import make_dir

    _write_or_fail(make_dir, plot, "--plot")
    d = fleet.delay
    written: list[Path] = _write_or_fail(
        plot_simulation,
        result,
        plot,
        bound,
        fleet.name,
        ("png", "svg"),
        d is not None,
        d is not None and d.seconds is not None,
    )
    if "_inputs" in result.meta:
        written += _write_or_fail(plot_actuators, result, plot, fleet.name)
    if "_log0" in result.meta:
        from auvform.plants.remus_plot import plot_guidance

        written += _write_or_fail(plot_guidance, result, plot, fleet.name)
    return written


def _witness_for(fleet: FleetConfig) -> list[Any]:
    from auvform.certification import CertifyOptions
    from auvform.certification import certify as run_certify

    res = run_certify(fleet, CertifyOptions(simulate=False))
    from auvform.report.evidence import witness_steps

    steps = witness_steps(res.witness)
    if steps is None:
        raise ValueError(f"no switching or delay witness to replay (verdict: {res.verdict})")
    return steps
