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
from typing import Annotated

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
    alpha: Annotated[
        float | None, typer.Option(help="Position gain α (overrides the file).")
    ] = None,
    beta: Annotated[
        float | None, typer.Option(help="Velocity gain β (overrides the file).")
    ] = None,
    T: Annotated[float | None, typer.Option("--T", help="Sampling period T in seconds.")] = None,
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
    from auvform.certify import CertifyOptions, invalid_result
    from auvform.certify import certify as run_certify

    for name, v in (("alpha", alpha), ("beta", beta), ("T", T)):
        if v is not None and not (v > 0 and v < float("inf")):
            err.print(f"auvform: error: --{name} must be a positive number, got {v}")
            raise typer.Exit(2)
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
    _render(results, fmt, output)
    if save_certificate is not None:
        _save_certificates(results, save_certificate)
    counts = {
        v: sum(r.verdict == v for r in results)
        for v in ("certified", "rejected", "inconclusive", "invalid")
    }
    if len(results) > 1 or fmt is not Format.text:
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
        err.print(f"auvform: error: {exc}", markup=False, soft_wrap=True)
        if format is Format.json:
            _emit(
                json.dumps(
                    {
                        "file": exc.file,
                        "verdict": "invalid",
                        "message": str(exc),
                        "line": exc.line,
                        "key": exc.key,
                    }
                ),
                None,
            )
        raise typer.Exit(2) from None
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


def main() -> None:
    """Console-script entry point."""
    app()
