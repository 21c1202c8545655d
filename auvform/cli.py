"""The `auvform` command line: parse, call the core, render. No numerics here.

Results and tables go to stdout; progress, warnings and errors go to stderr, so
``auvform certify --format json configs/ > out.json`` stays clean.
Exit codes: 0 all certified, 1 some not certified, 2 invalid input or usage.
"""

from __future__ import annotations

import enum
import os
import sys
from pathlib import Path
from typing import Annotated, NoReturn

import typer
from rich.console import Console

from auvform import __version__
from auvform.config import ConfigError, FleetConfig, load

app = typer.Typer(
    name="auvform",
    help=(
        "Certify, tune and simulate leader-follower formation control of AUVs.\n\n"
        "Example: auvform certify configs/"
    ),
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

out = Console(highlight=False, soft_wrap=False)
err = Console(stderr=True, highlight=False)


class Format(str, enum.Enum):
    text = "text"
    json = "json"
    github = "github"
    junit = "junit"


AlphaOption = Annotated[float | None, typer.Option(help="Position gain α (overrides the file).")]
BetaOption = Annotated[float | None, typer.Option(help="Velocity gain β (overrides the file).")]
PeriodOption = Annotated[float | None, typer.Option("--T", help="Sampling period T in seconds.")]


def _version(value: bool) -> None:
    if value:
        out.print(f"auvform {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Show the version."),
    ] = False,
) -> None:
    """Certify, tune and simulate leader-follower formation control of AUVs."""


def expand_paths(paths: list[Path]) -> list[str]:
    """Files as given; folders become every *.yaml / *.yml below them, sorted."""
    files: list[str] = []
    for p in paths:
        if p.is_dir() and p.suffix.lower() not in (".yaml", ".yml"):
            found = sorted(
                str(f)
                for f in p.rglob("*")
                if f.suffix.lower() in (".yaml", ".yml") and not f.is_dir()
            )
            files.extend(found)
        else:
            files.append(str(p))
    return files


def _check_gains(alpha: float | None, beta: float | None, T: float | None) -> None:
    """The same bounds as the fleet file's gains section, for the --alpha/--beta/--T overrides."""
    from auvform.config import MAX_GAIN, MAX_PERIOD

    for name, v, hi in (("alpha", alpha, MAX_GAIN), ("beta", beta, MAX_GAIN), ("T", T, MAX_PERIOD)):
        if v is not None and not (0 < v <= hi):
            err.print(f"auvform: error: --{name} must be a positive number at most {hi:g}, got {v}")
            raise typer.Exit(2)


def _invalid(problem: ConfigError | ValueError | str, fmt: Format) -> NoReturn:
    """Bad input: one line on stderr, an ``invalid`` document on stdout for JSON, exit 2."""
    err.print(f"auvform: error: {problem}", markup=False, soft_wrap=True)
    if fmt is Format.json:
        import json

        if isinstance(problem, ConfigError):
            doc = {"file": problem.file, "line": problem.line, "key": problem.key}
        else:
            doc = {"file": None, "line": None, "key": None}
        _emit(json.dumps({"verdict": "invalid", "message": str(problem), **doc}), None)
    raise typer.Exit(2)


def _load(file: str) -> FleetConfig:
    return load(file)


def _emit(text: str, output: Path | None) -> None:
    if output is None:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
        sys.stdout.flush()
    else:
        output.write_text(text if text.endswith("\n") else text + "\n", encoding="utf-8")


@app.command()
def certify(
    paths: Annotated[
        list[Path], typer.Argument(help="Fleet files or folders (every *.yaml/*.yml below).")
    ],
    alpha: AlphaOption = None,
    beta: BetaOption = None,
    T: PeriodOption = None,
    format: Annotated[
        Format | None,
        typer.Option("--format", "-f", help="Output format (github by default on GitHub Actions)."),
    ] = None,
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write the report here.")
    ] = None,
    simulate: Annotated[
        bool, typer.Option("--simulate/--no-simulate", help="Confirm each verdict by simulation.")
    ] = True,
    search_depth: Annotated[
        int, typer.Option(min=1, max=40, help="Longest switching product searched for a witness.")
    ] = 8,
    time_budget: Annotated[
        float, typer.Option(min=0.1, help="Seconds allowed per file for the switching analysis.")
    ] = 20.0,
    save_certificate: Annotated[
        Path | None,
        typer.Option(help="Write the verified Lyapunov matrices and modes to this .npz file."),
    ] = None,
) -> None:
    """Certify that each fleet holds formation: certified, rejected (with a witness) or inconclusive.

    Example: auvform certify configs/paper-example-3.yaml --format json
    """
    from auvform.certify import CertifyOptions, internal_error_result, invalid_result
    from auvform.certify import certify as run_certify

    _check_gains(alpha, beta, T)
    fmt = format or (Format.github if os.environ.get("GITHUB_ACTIONS") == "true" else Format.text)
    files = expand_paths(paths)
    if not files:
        err.print("auvform: error: no *.yaml or *.yml files found in " + ", ".join(map(str, paths)))
        raise typer.Exit(2)
    opts = CertifyOptions(simulate=simulate, search_depth=search_depth, time_budget=time_budget)
    results = []
    for f in files:
        try:
            fleet = _load(f).with_gains(alpha, beta, T)
            results.append(run_certify(fleet, opts))
        except ConfigError as exc:
            results.append(invalid_result(exc))
            err.print(f"auvform: error: {exc}", markup=False, highlight=False, soft_wrap=True)
        except Exception as exc:  # a bug: never certify, never hide it, never stop the gate
            results.append(internal_error_result(f, exc))
            err.print(
                f"auvform: internal error (please report): {f}: {type(exc).__name__}: {exc}",
                markup=False,
                soft_wrap=True,
            )
    _render(results, fmt, output)
    if save_certificate is not None:
        _save_certificates(results, save_certificate)
    counts = {
        v: sum(r.verdict == v for r in results)
        for v in ("certified", "rejected", "inconclusive", "invalid")
    }
    err.print(
        f"{counts['certified']} certified, {counts['rejected']} rejected, "
        f"{counts['inconclusive']} inconclusive, {counts['invalid']} invalid "
        f"in {len(results)} file{'s' if len(results) != 1 else ''}"
    )
    code = 2 if counts["invalid"] else (0 if counts["certified"] == len(results) else 1)
    raise typer.Exit(code)


def _render(results, fmt: Format, output: Path | None) -> None:
    from auvform import report

    if fmt is Format.json:
        _emit(report.results_to_json(results), output)
    elif fmt is Format.github:
        from auvform.report.github import render_github

        _emit(render_github(results), output)
    elif fmt is Format.junit:
        from auvform.report.junit import render_junit

        _emit(render_junit(results), output)
    else:
        if output is not None:
            with output.open("w", encoding="utf-8") as fh:
                report.render_text(results, Console(file=fh, highlight=False, width=120))
        else:
            report.render_text(results, out)


def _save_certificates(results, path: Path) -> None:
    import numpy as np

    arrays = {}
    for r in results:
        for i, (label, cert, mats) in enumerate(r.certificates):
            prefix = f"{r.name}.{label}" if len(results) > 1 else label
            arrays[f"{prefix}.P"] = cert.P
            arrays[f"{prefix}.gamma"] = np.array(cert.gamma)
            for j, A in enumerate(mats):
                arrays[f"{prefix}.mode{j}"] = A
            del i
    if not arrays:
        err.print("auvform: no certificate to save (nothing was certified by a Lyapunov function)")
        return
    np.savez(path, **arrays)
    err.print(f"auvform: wrote {len(arrays)} arrays to {path}")


@app.command()
def topology(
    file: Annotated[Path, typer.Argument(help="A fleet file.")],
    format: Annotated[Format, typer.Option("--format", "-f", help="text or json.")] = Format.text,
) -> None:
    """Show each topology: links, reachability, eigenvalues of B + L.

    Example: auvform topology configs/paper-example-2.yaml
    """
    import json

    from auvform.report import render_topology
    from auvform.report.json import jsonable
    from auvform.topology import analyze_topology

    try:
        fleet = _load(str(file))
    except ConfigError as exc:
        _invalid(exc, format)
    analyses = [analyze_topology(t) for t in fleet.topologies]
    if format is Format.json:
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
        _emit(json.dumps(jsonable(doc), indent=2), None)
    else:
        render_topology(fleet.path, analyses, out)
    raise typer.Exit(0 if all(a.reachable for a in analyses) else 1)


@app.command()
def schema() -> None:
    """Print the JSON Schema (draft 2020-12) of the fleet file format, for editors.

    Example: auvform schema > fleet.schema.json
    """
    import json

    from auvform.schema import fleet_schema

    _emit(json.dumps(fleet_schema(), indent=2), None)


def main() -> None:
    """Console-script entry point."""
    app()


class Plant(str, enum.Enum):
    double_integrator = "double-integrator"
    remus100 = "remus100"


@app.command()
def simulate(
    file: Annotated[Path, typer.Argument(help="A fleet file.")],
    runs: Annotated[
        int | None, typer.Option(min=1, max=100_000, help="Monte-Carlo runs (seeded).")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Write PNG and SVG figures into this folder.")
    ] = None,
    save: Annotated[
        Path | None, typer.Option(help="Write run 0's trajectories to FILE.npz or FILE.csv.")
    ] = None,
    format: Annotated[Format, typer.Option("--format", "-f", help="text or json.")] = Format.text,
    path: Annotated[
        str | None, typer.Option(help="Leader path: paper-2d, paper-3d, line, waypoints.")
    ] = None,
    duration: Annotated[float | None, typer.Option(min=0.0, help="Seconds to simulate.")] = None,
    seed: Annotated[
        int | None, typer.Option(min=0, help="Seed for initial states and delay draws.")
    ] = None,
    delay_schedule: Annotated[
        str | None,
        typer.Option(
            help="random, max, constant, constant:D, witness, or a comma list like 3,4,2."
        ),
    ] = None,
    topology_schedule: Annotated[
        str | None, typer.Option(help="random, witness, or name:samples,name:samples.")
    ] = None,
    tolerance: Annotated[
        float | None, typer.Option(min=0.0, help="Formation tolerance in metres.")
    ] = None,
    alpha: AlphaOption = None,
    beta: BetaOption = None,
    T: PeriodOption = None,
    plant: Annotated[
        Plant, typer.Option(help="double-integrator (the paper's model (7)) or remus100.")
    ] = Plant.double_integrator,
    params: Annotated[
        str, typer.Option(help="REMUS parameter set: prestero or fossen.")
    ] = "prestero",
    saturation: Annotated[
        bool, typer.Option("--saturation/--no-saturation", help="Fin and thrust limits (remus100).")
    ] = True,
    lag: Annotated[
        float | None, typer.Option(min=0.0, help="First-order actuator lag in seconds (remus100).")
    ] = None,
    substeps: Annotated[
        int, typer.Option(min=1, max=1000, help="RK4 substeps per sample period (remus100).")
    ] = 4,
) -> None:
    """Simulate the fleet in closed loop: trajectories, errors and honest formation metrics.

    Exit 0 when every run converged to its formation, 1 otherwise. With --plant remus100 the
    fleet is a nonlinear 5-DOF torpedo AUV under feedback linearization (run 0 only); T_v and
    T_w are virtual thrusters (a REMUS has none).

    Example: auvform simulate configs/paper-example-1.yaml --plot out/
    """
    import json

    from auvform.report.json import jsonable
    from auvform.simulate import simulate as run_simulation
    from auvform.simulate import spec_from_fleet

    overrides: dict = {
        "runs": runs,
        "path": path,
        "duration": duration,
        "seed": seed,
        "tolerance": tolerance,
    }
    try:
        fleet = _load(str(file)).with_gains(alpha, beta, T)
        if delay_schedule is not None:
            overrides["delay_schedule"] = _parse_delay_schedule(delay_schedule)
        if topology_schedule is not None:
            overrides["topology_schedule"] = _parse_topology_schedule(topology_schedule)
        if "witness" in (delay_schedule or "", topology_schedule or ""):
            overrides["witness"] = _witness_for(fleet)
        spec = spec_from_fleet(fleet, **overrides)
        if plant is Plant.remus100:
            from auvform.plants.closed_loop import run_plant

            if spec.runs > 1:
                err.print("auvform: warning: --plant remus100 simulates run 0 only")
            with _progress("simulating through the REMUS 100 plant"):
                result = run_plant(
                    fleet,
                    spec,
                    "remus100",
                    params,
                    saturation=saturation,
                    lag=lag or None,
                    substeps=substeps,
                )
            for w in result.meta.get("warnings", []):
                err.print(f"auvform: warning: {w}", markup=False, soft_wrap=True)
        else:
            from rich.progress import Progress

            with Progress(console=err, transient=True, disable=not err.is_terminal) as bar:
                task = bar.add_task(f"simulating {spec.runs} run(s)", total=None)
                result = run_simulation(
                    fleet, spec, progress=lambda k, total: bar.update(task, advance=k, total=total)
                )
    except ConfigError as exc:
        _invalid(exc, format)
    except ValueError as exc:
        _invalid(f"{file}: {exc}", format)
    summary = result.summary()
    summary["file"] = fleet.path
    if plot is not None:
        from auvform.plot import plot_simulation

        rate = None
        if fleet.gains.complete():
            from auvform.certify import CertifyOptions
            from auvform.certify import certify as run_certify

            verdict = run_certify(fleet, CertifyOptions(simulate=False, time_budget=10.0))
            rate = verdict.rate if verdict.verdict == "certified" else None
        written = plot_simulation(result, plot, rate=rate, title=fleet.name)
        if "_inputs" in result.meta:
            from auvform.plot import plot_actuators

            written += plot_actuators(result, plot, title=fleet.name)
        summary["figures"] = [str(p) for p in written]
        err.print(f"auvform: wrote {len(written)} figures to {plot}")
    if save is not None:
        _save_trajectories(result, save)
        err.print(f"auvform: wrote {save}")
    if format is Format.json:
        _emit(json.dumps(jsonable(summary), indent=2), None)
    else:
        _render_simulation(summary)
    raise typer.Exit(0 if summary["converged"] else 1)


def _parse_delay_schedule(text: str):
    if "," in text or text.isdigit():
        try:
            return [int(x) for x in text.split(",") if x.strip()]
        except ValueError:
            raise typer.BadParameter(
                f"not a list of delays: {text!r}", param_hint="--delay-schedule"
            ) from None
    return text


def _parse_topology_schedule(text: str):
    if ":" not in text:
        return text
    items = []
    for part in text.split(","):
        name, _, samples = part.partition(":")
        try:
            items.append([name.strip(), int(samples)])
        except ValueError:
            raise typer.BadParameter(
                f"expected name:samples, got {part!r}", param_hint="--topology-schedule"
            ) from None
    return items


def _witness_for(fleet: FleetConfig) -> list:
    from auvform.certify import CertifyOptions
    from auvform.certify import certify as run_certify

    res = run_certify(fleet, CertifyOptions(simulate=False))
    if res.witness is None or "sequence" not in res.witness:
        raise ValueError(f"no switching or delay witness to replay (verdict: {res.verdict})")
    return list(res.witness["sequence"])


class _progress:
    """A rich spinner on stderr while a long simulation runs (silent when stderr is not a TTY)."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.status = None

    def __enter__(self):
        if err.is_terminal:
            self.status = err.status(self.text)
            self.status.__enter__()
        return self

    def __exit__(self, *exc):
        if self.status is not None:
            self.status.__exit__(*exc)
        return False


def _safe(text: str) -> str:
    """A file name for rich markup: escaped (auvform.report.escape), then markup-quoted."""
    from rich.markup import escape as markup_escape

    from auvform.report.escape import escape

    return markup_escape(escape(text))


def _render_simulation(s: dict) -> None:
    from rich.table import Table

    def m(x):
        return "–" if x is None else f"{x:.4g}"

    title = (
        "CONVERGED" if s["converged"] else ("DIVERGED" if s["diverged_runs"] else "NOT CONVERGED")
    )
    style = "bold green" if s["converged"] else "bold red"
    out.print(
        f"[{style}]{title}[/]  {_safe(s['file'])}  ({s['path']}, {s['duration']:.1f} s, {s['steps']} steps, {s['runs']} run(s))"
    )
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column("metric", style="bold")
    t.add_column("value")
    t.add_row("  final error", f"{m(s['final_error'])} m (tolerance {m(s['tolerance'])} m)")
    t.add_row("  settling time", f"{m(s['settling_time'])} s")
    t.add_row("  max error after settling", f"{m(s['max_error_after_settling'])} m")
    t.add_row("  rms error", f"{m(s['rms_error'])} m")
    t.add_row("  diverged at", "never" if s["diverged_at"] is None else f"{s['diverged_at']:.1f} s")
    if "plant" in s and s["plant"] == "remus100":
        t.add_row(
            "  plant", f"remus100 ({s['params']}), saturation {'on' if s['saturation'] else 'off'}"
        )
        for name, a in s.get("actuators", {}).items():
            lim = (
                "virtual (a REMUS has none)"
                if a["limit"] is None
                else f"limit {a['limit']:.3g} {a['unit']}, beyond it {100 * a['saturated_fraction']:.1f} %"
            )
            t.add_row(f"  {name}", f"peak {a['peak']:.3g} {a['unit']}, rms {a['rms']:.3g}; {lim}")
        di = s.get("double_integrator", {})
        t.add_row(
            "  double integrator (7)",
            f"final error {m(di.get('final_error'))} m, max difference {m(s.get('max_position_difference'))} m",
        )
        t.add_row("  reading", s.get("diagnosis", ""))
    if s["runs"] > 1:
        t.add_row("  converged runs", f"{s['converged_runs']} of {s['runs']}")
        sp = s["spread"]["final_error"]
        t.add_row(
            "  final error spread",
            f"min {m(sp['min'])}, median {m(sp['median'])}, max {m(sp['max'])} m",
        )
    out.print(t)


def _save_trajectories(result, path: Path) -> None:
    import numpy as np

    if path.suffix == ".csv":
        n = result.followers.shape[1]
        header = ["t"] + [f"leader_{c}" for c in ("x", "y", "z", "theta", "psi")]
        cols = [result.t[:, None], result.leader]
        for i in range(n):
            header += [f"auv{i + 1}_{c}" for c in ("x", "y", "z", "theta", "psi")]
            cols.append(result.followers[:, i, :])
        header += [f"auv{i + 1}_error" for i in range(n)]
        cols.append(result.follower_error)
        np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(header), comments="")
    else:
        np.savez(
            path,
            t=result.t,
            leader=result.leader,
            followers=result.followers,
            leader_velocity=result.leader_velocity,
            follower_velocity=result.follower_velocity,
            follower_error=result.follower_error,
            error=result.error,
            delays=result.delays if result.delays is not None else np.zeros(0),
            topology=result.topology,
        )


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
    alpha: Annotated[
        str | None, typer.Option(help="START:STOP:NUM (inclusive) or a value.")
    ] = None,
    beta: Annotated[str | None, typer.Option(help="START:STOP:NUM (inclusive) or a value.")] = None,
    T: Annotated[
        str | None, typer.Option("--T", help="START:STOP:NUM (inclusive) or a value.")
    ] = None,
    delay: Annotated[
        str | None, typer.Option(help="MIN:MAX samples (overrides the file), or 'none'.")
    ] = None,
    varying: Annotated[
        bool | None, typer.Option("--varying/--constant", help="Time-varying or constant delay.")
    ] = None,
    format: Annotated[Format, typer.Option("--format", "-f", help="text or json.")] = Format.text,
    out_file: Annotated[
        Path | None, typer.Option("--out", help="Write the grid to FILE.csv or FILE.npz.")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Draw the feasible region to FILE.png or FILE.svg.")
    ] = None,
    top: Annotated[
        int, typer.Option(min=1, max=100, help="Certify up to this many best points.")
    ] = 5,
    margin: Annotated[
        float, typer.Option(min=0.0, max=0.5, help="Rank only points with ρ ≤ 1 − margin.")
    ] = 0.0,
    certify_best: Annotated[
        bool, typer.Option("--certify/--no-certify", help="Certify the best points.")
    ] = True,
    budget: Annotated[
        float, typer.Option(min=0.0, help="Seconds allowed for certifying candidates.")
    ] = 60.0,
) -> None:
    """Sweep (α, β, T): the exact feasible region, the paper's region, and the best certified gains.

    Example: auvform sweep --delay 1:4
    """
    import json
    import time

    import numpy as np

    from auvform.config import Delay
    from auvform.report.json import jsonable
    from auvform.sweep import Grid, parse_range
    from auvform.sweep import sweep as run_sweep

    t_start = time.perf_counter()
    path = file if file is not None else _default_fleet()
    try:
        fleet = _load(str(path))
        d = fleet.delay
        if delay is not None:
            if delay.lower() == "none":
                d = None
            else:
                lo, _, hi = delay.partition(":")
                try:
                    lo_i, hi_i = int(lo), int(hi or lo)
                except ValueError:
                    raise ValueError(f"--delay: expected MIN:MAX samples, got {delay!r}") from None
                if not 0 <= lo_i <= hi_i <= 50:
                    raise ValueError(f"--delay: need 0 <= MIN <= MAX <= 50, got {delay!r}")
                d = Delay(lo_i, hi_i, True if varying is None else varying)
        if d is not None and varying is not None:
            d = Delay(d.min, d.max, varying)
        fleet = fleet.with_delay(d)
        if d is None:
            defaults = ("0.01:1:100", "0.01:2:100", "0.05:0.5:100")
        else:
            defaults = ("0.01:0.5:40", "0.05:2:40", "0.1:0.5:3")
        grid = Grid(
            parse_range(alpha or defaults[0], "alpha"),
            parse_range(beta or defaults[1], "beta"),
            parse_range(T or defaults[2], "T"),
        )
        if grid.points > 10**9:
            raise ValueError(f"grid of {grid.points} points is too large (at most 10^9)")
    except (ConfigError, ValueError) as exc:
        _invalid(exc, format)

    from rich.progress import Progress

    with Progress(console=err, transient=True, disable=not err.is_terminal) as bar:
        task = bar.add_task("sweeping", total=grid.points)
        result = run_sweep(
            fleet,
            grid,
            top=max(top, 200),
            margin=margin,
            progress=lambda k, _n: bar.advance(task, k),
        )
    doc = _sweep_doc(fleet, result, top, certify_best, budget)
    if out_file is not None:
        _write_grid(result, out_file)
        err.print(f"auvform: wrote {out_file}")
    if plot is not None:
        from auvform.plot import plot_sweep

        plot_sweep(result, plot, best=doc["best"], paper=doc.get("file_gains"), title=fleet.name)
        err.print(f"auvform: wrote {plot}")
    doc["process_seconds"] = time.perf_counter() - t_start
    if format is Format.json:
        _emit(json.dumps(jsonable(doc), indent=2), None)
    else:
        _render_sweep(doc)
    del np
    raise typer.Exit(0 if doc["best"] and doc["best"].get("verdict") == "certified" else 1)


def _sweep_doc(fleet: FleetConfig, result, top: int, certify_best: bool, budget: float) -> dict:
    import numpy as np

    from auvform.sweep import Grid, ranked_candidates
    from auvform.sweep import certify_best as certify_best_points
    from auvform.sweep import sweep as run_sweep

    doc: dict = {
        "file": fleet.path,
        "points": result.points,
        "feasible": result.feasible,
        "theorem_feasible": result.theorem_feasible,
        "disagreements": result.disagreements if result.delay is None else None,
        "theorem_accepts_unstable": result.theorem_accepts_unstable
        if result.delay is not None
        else None,
        "theorem_rejects_stable": result.theorem_rejects_stable
        if result.delay is not None
        else None,
        "grid": result.grid.describe(),
        "delay": None
        if result.delay is None
        else {"min": result.delay.min, "max": result.delay.max, "varying": result.delay.varying},
        "seconds": result.seconds,
        "microseconds_per_point": 1e6 * result.seconds / max(1, result.points),
        "extreme_eigenvalues_only": result.extreme_eigenvalues_only,
        "notes": list(result.notes),
    }
    if certify_best:
        ranked, best, notes = certify_best_points(fleet, result, top=top, budget=budget)
        doc["notes"] += notes
        if best is None and ranked:
            best = dict(ranked[0])
    else:
        ranked = ranked_candidates(result)
        best = dict(ranked[0]) if ranked else None
    doc["best"] = best
    doc["top"] = ranked[:top] + [c for c in ranked[top:] if "verdict" in c]
    g = fleet.gains
    if g.complete():
        one = run_sweep(
            fleet, Grid(np.array([g.alpha]), np.array([g.beta]), np.array([g.T])), top=1
        )
        rho_file = float(one.rho.ravel()[0])
        info = {
            "alpha": g.alpha,
            "beta": g.beta,
            "T": g.T,
            "rho": rho_file,
            "theorem": bool(one.theorem.ravel()[0]),
        }
        if result.rho is not None and rho_file < 1:
            info["rank"] = int(np.count_nonzero(result.rho < rho_file)) + 1
        doc["file_gains"] = info
    return doc


def _write_grid(result, path: Path) -> None:
    import numpy as np

    if result.rho is None:
        raise typer.BadParameter("the grid is too large to keep; use a smaller grid with --out")
    A, B, Tm = np.meshgrid(result.grid.alpha, result.grid.beta, result.grid.T, indexing="ij")
    if path.suffix == ".npz":
        np.savez(
            path,
            alpha=result.grid.alpha,
            beta=result.grid.beta,
            T=result.grid.T,
            rho=result.rho,
            theorem=result.theorem,
        )
    else:
        data = np.column_stack(
            [
                A.ravel(),
                B.ravel(),
                Tm.ravel(),
                result.rho.ravel(),
                (result.rho.ravel() < 1),
                result.theorem.ravel(),
            ]
        )
        np.savetxt(
            path,
            data,
            delimiter=",",
            header="alpha,beta,T,rho,feasible,theorem",
            comments="",
            fmt=["%.9g", "%.9g", "%.9g", "%.9g", "%d", "%d"],
        )


def _render_sweep(doc: dict) -> None:
    from rich.table import Table

    g = doc["grid"]
    out.print(
        f"[bold]sweep[/] {_safe(doc['file'])}: {doc['points']} points "
        f"(α {g['alpha'][0]:g}…{g['alpha'][1]:g} ×{g['alpha'][2]}, β {g['beta'][0]:g}…{g['beta'][1]:g} ×{g['beta'][2]}, "
        f"T {g['T'][0]:g}…{g['T'][1]:g} ×{g['T'][2]})"
        + (
            f", delay {doc['delay']['min']}–{doc['delay']['max']} ({'varying' if doc['delay']['varying'] else 'constant'})"
            if doc["delay"]
            else ""
        )
    )
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column("k", style="bold")
    t.add_column("v")
    t.add_row(
        "  exactly feasible",
        f"{doc['feasible']} ({100 * doc['feasible'] / max(1, doc['points']):.1f} %)",
    )
    t.add_row("  paper's theorem accepts", f"{doc['theorem_feasible']}")
    if doc["delay"] is None:
        t.add_row("  disagreements (theorem 1 vs spectrum)", str(doc["disagreements"]))
    else:
        t.add_row("  Theorem 2 accepts, loop unstable", str(doc["theorem_accepts_unstable"]))
        t.add_row("  Theorem 2 rejects, loop stable", str(doc["theorem_rejects_stable"]))
    t.add_row(
        "  grid evaluation",
        f"{doc['seconds']:.3f} s ({doc['microseconds_per_point']:.3g} µs per point)",
    )
    out.print(t)
    if doc["top"]:
        tb = Table(title="best points (smallest worst-case ρ)", title_justify="left")
        for col in ("rank", "α", "β", "T", "ρ", "verdict", "settling (s)"):
            tb.add_column(col)
        for c in doc["top"]:
            st = c.get("settling_time")
            tb.add_row(
                str(c["rank"]),
                f"{c['alpha']:.4g}",
                f"{c['beta']:.4g}",
                f"{c['T']:.4g}",
                f"{c['rho']:.6f}",
                c.get("verdict", "–"),
                "–" if st is None else f"{st:.1f}",
            )
        out.print(tb)
    b = doc["best"]
    if b:
        out.print(
            f"best: α = {b['alpha']:.4g}, β = {b['beta']:.4g}, T = {b['T']:.4g}, ρ = {b['rho']:.6f}"
            + (f", {b['verdict']}" if "verdict" in b else "")
        )
    for note in doc.get("notes", []):
        out.print(f"note: {note}")
    fg = doc.get("file_gains")
    if fg:
        out.print(
            f"file's gains: α = {fg['alpha']:g}, β = {fg['beta']:g}, T = {fg['T']:g}, ρ = {fg['rho']:.6f}"
            + (f", rank {fg['rank']} of {doc['feasible']} feasible points" if "rank" in fg else "")
        )
