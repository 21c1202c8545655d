"""Benchmark: acoustic fleets (issue 24) as whole ``auvform certify`` processes, one table.

For every fleet of bench/fleets/ and examples/acoustic-line.yaml: followers, states of the
reduced lift n(d_max + 2), the delay range, the verdict, the bounds lower ≤ JSR ≤ upper and the
method of the ``switching`` check, from ``auvform certify FILE --no-simulate -f json``; wall
seconds, and CPU seconds and peak resident memory of that process (``os.wait4``: its own
rusage, ru_maxrss). Then, for the table of bench/run.py, the same-run baseline of the symmetric
fleets: the structured solve of a common quadratic function on the whole lift
(`auvform.lmi.solve_graph`, what certify did before `auvform.symmetry`) against the blocks
(`auvform.symmetry.symmetric_quadratic`), both verified on the whole modes, both on one BLAS
thread.

    python bench/acoustic.py            # the table (several minutes) and the baseline
    python bench/acoustic.py --quick    # a 6-follower ring only: the baseline row (seconds)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

FLEETS = [
    *sorted((ROOT / "bench" / "fleets").glob("*.yaml")),
    ROOT / "examples" / "acoustic-line.yaml",
]
SYMMETRIC = ("ring10",)
QUICK_RING = "\n".join(
    [
        "version: 1",
        "name: ring6",
        "followers: 6",
        "topologies:",
        "  - leader: [1, 4]",
        "    edges: [[1,2],[2,1],[2,3],[3,2],[3,4],[4,3],[4,5],[5,4],[5,6],[6,5],[6,1],[1,6]]",
        "gains: {alpha: 0.068, beta: 0.272, T: 0.2}",
        "delay: {min: 0, max: 4, varying: true}",
        "",
    ]
)


def certify_process(path: Path) -> dict[str, object]:
    """One whole ``auvform certify --no-simulate -f json`` process: its row of the table."""
    from auvform.config import load

    fleet = load(path)
    d = fleet.delay
    states = fleet.followers * (2 if d is None else d.max + 2)
    with tempfile.TemporaryFile() as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-m", "auvform", "certify", str(path), "--no-simulate", "-f", "json"],
            stdout=out,
            stderr=subprocess.DEVNULL,
            cwd=ROOT,
        )
        _pid, status, ru = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read().decode()
    row: dict[str, object] = {
        "fleet": path.stem,
        "followers": fleet.followers,
        "states": states,
        "delay": "none" if d is None else f"{d.min}..{d.max}" + (" varying" if d.varying else ""),
        "wall": wall,
        "cpu": ru.ru_utime + ru.ru_stime,
        "rss_mb": ru.ru_maxrss / 1024,
        "exit": proc.returncode,
    }
    try:
        res = json.loads(text)["results"][0]
    except (ValueError, KeyError, IndexError):
        row.update(verdict=f"exit {proc.returncode}", lower=None, upper=None, method="")
        return row
    sw = next((c for c in res.get("checks", []) if c.get("name") == "switching"), {})
    row.update(
        verdict=res.get("verdict", "?"),
        lower=sw.get("lower"),
        upper=sw.get("upper"),
        method=sw.get("method") or res.get("method") or "",
    )
    return row


def _num(x: object) -> str:
    return f"{x:.6f}" if isinstance(x, float) and math.isfinite(x) else "–"


def table(rows: list[dict[str, object]]) -> str:
    head = (
        "| fleet | followers | lift states | delay | verdict | lower | upper | method "
        "| wall | CPU | peak memory |\n|---|---:|---:|---|---|---:|---:|---|---:|---:|---:|"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r['fleet']} | {r['followers']} | {r['states']} | {r['delay']} | {r['verdict']} "
            f"| {_num(r['lower'])} | {_num(r['upper'])} | {r['method']} | {r['wall']:.1f} s "
            f"| {r['cpu']:.1f} s | {r['rss_mb']:.0f} MB |"
        )
    return "\n".join(lines)


def _symmetric_modes(text: str | None, name: str):
    import numpy as np

    from auvform.config import load, loads
    from auvform.spectra import reduced_delay_matrix
    from auvform.symmetry import fleet_symmetries

    fleet = loads(text) if text is not None else load(ROOT / "bench" / "fleets" / f"{name}.yaml")
    g, top, dl = fleet.gains, fleet.topologies[0], fleet.delay
    assert dl is not None
    mats = [
        np.asarray(reduced_delay_matrix(top, g.alpha, g.beta, g.T, d, dl.max), dtype=float)
        for d in dl.values
    ]
    return mats, fleet_symmetries(fleet)


def baseline_row(name: str, text: str | None = None):
    """Whole-lift structured solve vs the symmetry blocks, in this process."""
    from _common import Row

    from auvform._threads import single_blas
    from auvform.lmi import LyapunovGraph, solve_graph, verify_graph_certificate
    from auvform.switching import MAX_LMI_WORK
    from auvform.symmetry import symmetric_quadratic

    mats, perms = _symmetric_modes(text, name)
    graph = LyapunovGraph.common(mats)

    def check(Ps):
        c = verify_graph_certificate(Ps, graph.edges)
        return c.gamma if c is not None and c.proven else math.inf

    with single_blas():
        t0 = time.perf_counter()
        run = solve_graph(graph, check=check, stop_below=1.0, max_work=MAX_LMI_WORK)
        base = time.perf_counter() - t0
        t0 = time.perf_counter()
        got = symmetric_quadratic(mats, perms, MAX_LMI_WORK)
        ours = time.perf_counter() - t0
    g = math.inf if got is None else got[2]
    N = mats[0].shape[0]
    return Row(
        f"common quadratic function, symmetric {name} ({N} states, {len(mats)} modes)",
        f"auvform.lmi.solve_graph on the whole lift, γ = {run.checked:.6f}",
        base,
        f"auvform.symmetry.symmetric_quadratic (blocks), γ = {g:.6f}",
        ours,
        "both verified on the whole modes",
    )


def run(quick: bool = False) -> list:
    """Rows for bench/run.py: the symmetry baseline (a 6-follower ring with --quick)."""
    if quick:
        return [baseline_row("ring6", QUICK_RING)]
    return [baseline_row(name) for name in SYMMETRIC]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the baseline row of a small ring only")
    args = ap.parse_args()
    print(
        f"load average {os.getloadavg()[0]:.1f} at the start, {os.cpu_count()} cores",
        file=sys.stderr,
    )
    if not args.quick:
        rows = []
        for path in FLEETS:
            rows.append(certify_process(path))
            print(
                f"{path.name}: {rows[-1]['verdict']} in {rows[-1]['wall']:.1f} s", file=sys.stderr
            )
        print(table(rows))
        print()
    for r in run(args.quick):
        print(
            f"{r.benchmark}: {r.baseline} {r.baseline_seconds:.2f} s | {r.ours} "
            f"{r.ours_seconds:.2f} s | {r.ratio:.1f}×"
        )
    print(f"load average {os.getloadavg()[0]:.1f} at the end", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
