"""Benchmark: tuning where certification needs the structured solver (`auvform.frontier`).

`auvform sweep FILE --T 0.2` on the fleets of bench/fleets/ whose points need the structured
solver (the 6-follower two-way line: one 42-state block, five delay modes): the search for the
best certified grid point (`auvform.frontier.FrontierSearch`: rank 1, the ranking's tenths,
then a pattern search towards better ranks), in the same run

* auvform: each point first re-verifies the certificates of the nearest certified points on
  its own modes, and solves warm started from the nearest certified point's function;
* the naive baseline: the same search with every point certified from scratch (no neighbour's
  certificate, every solve from the preconditioner: ``FrontierSearch(reuse=False)``).

Every certificate kept by either is re-checked here on its point's own modes by
`auvform.switching.verify_quadratic_certificate`. Times are CPU seconds of this process (one
BLAS thread) and wall seconds; the ratio is baseline / auvform. With --process, the whole
``auvform sweep FILE --T 0.2`` process (wall seconds, exit code, the best point).

    python bench/tune.py              # line6 (about a minute of CPU: the baseline is slower)
    python bench/tune.py --process    # also the whole process
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

FLEETS = ROOT / "bench" / "fleets"


def _search(name: str, reuse: bool) -> dict[str, object]:
    from auvform import frontier
    from auvform import sweep as sw
    from auvform.cli.sweep import _sweep_fleet_and_grid
    from auvform.switching import verify_quadratic_certificate

    fleet, grid, _ = _sweep_fleet_and_grid(
        str(FLEETS / f"{name}.yaml"), "text", (None, None, "0.2"), None, None, None
    )
    result = sw.sweep(fleet, grid, top=200, arrays_needed=False)
    ranked = sw.ranked_candidates(result)
    cpu, wall = time.process_time(), time.perf_counter()
    s = frontier.FrontierSearch(fleet, result, ranked, 400, lambda: False, reuse=reuse)
    best = s.first(5)
    if best is not None:
        best = s.improve(best)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    checked = 0
    for ix, seen in s.seen.items():
        if seen.certs is None:
            continue
        pt = s.point(ix)
        for blk, c in zip(pt.blocks, seen.certs, strict=True):
            v = verify_quadratic_certificate(c.P, blk, method="bench")
            assert v is not None and v.gamma < 1.0, (name, ix)
            checked += 1
    return {
        "rank": None if best is None else s.entry(best)["rank"],
        "examined": s.examined,
        "solves": s.solves,
        "reused": s.reused,
        "certified": sum(1 for x in s.seen.values() if x.certs is not None),
        "checked": checked,
        "cpu": cpu,
        "wall": wall,
    }


def _process(name: str) -> tuple[float, int, str]:
    exe = Path(sys.executable).with_name("auvform")
    t = time.perf_counter()
    r = subprocess.run(
        [str(exe), "sweep", str(FLEETS / f"{name}.yaml"), "--T", "0.2", "--quiet"],
        capture_output=True,
        text=True,
        check=False,
    )
    best = next((ln for ln in r.stdout.splitlines() if ln.startswith("best:")), "")
    return time.perf_counter() - t, r.returncode, best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fleets", nargs="*", default=["line6"])
    ap.add_argument("--process", action="store_true")
    args = ap.parse_args()
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min)")
    head = "fleet      search     best rank  points  solves  reused  checked  CPU s   wall s"
    print(head)
    for name in args.fleets:
        rows = {}
        for label, reuse in (("auvform", True), ("baseline", False)):
            r = rows[label] = _search(name, reuse)
            print(
                f"{name:<10} {label:<10} {r['rank']!s:>9}  {r['examined']:>6}  {r['solves']:>6}  "
                f"{r['reused']:>6}  {r['checked']:>7}  {r['cpu']:>6.1f}  {r['wall']:>7.1f}"
            )
        a, b = rows["auvform"], rows["baseline"]
        print(
            f"{name:<10} ratio (baseline / auvform): CPU {b['cpu'] / a['cpu']:.2f}×, "  # type: ignore[operator]
            f"wall {b['wall'] / a['wall']:.2f}×, solves {b['solves'] / a['solves']:.2f}×"  # type: ignore[operator]
        )
        if args.process:
            wall, code, best = _process(name)
            print(f"{name:<10} process: auvform sweep --T 0.2: {wall:.1f} s, exit {code}; {best}")


if __name__ == "__main__":
    main()
