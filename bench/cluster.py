"""Benchmark: beyond one process. One process against ``--jobs 2`` and against a 2-worker
Dask ``LocalCluster`` (``--scheduler``), whole processes, in the same run, outputs compared.

Rows (full runs): a gate over every shipped fleet file (``certify``), 1,000 Monte-Carlo runs
of Example 3 (``simulate``), a sweep certifying its candidates one by one (``sweep`` of a
constant-delay fleet), and 16 REMUS 100 runs (``simulate --plant remus100``, shortened with
``--duration``). ``--quick`` (CI) runs the gate with ``--jobs 2`` only: starting a cluster
takes seconds. To time a real cluster instead of the local one, start it by hand (``dask
scheduler`` on one machine, ``dask worker tcp://HOST:8786`` on each of the others, all with the
same auvform) and pass its address:

    python bench/cluster.py [--quick] [--scheduler tcp://HOST:8786]
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

GATE = [str(p) for p in sorted((ROOT / "configs").glob("*.yaml"))] + [
    str(p) for p in sorted((ROOT / "examples").glob("*.yaml"))
]
SWEEP = [
    "sweep",
    str(ROOT / "configs" / "paper-example-2.yaml"),
    "--delay",
    "1:3",
    "--constant",
    "--alpha",
    "0.3:0.5:40",
    "--beta",
    "0.05:0.3:40",
    "--T",
    "0.2",
    "--top",
    "8",
    "-f",
    "json",
]
SIMULATE = ["simulate", str(ROOT / "configs" / "paper-example-3.yaml"), "--runs", "1000"]
REMUS = [
    "simulate",
    str(ROOT / "configs" / "paper-example-1.yaml"),
    "--plant",
    "remus100",
    "--runs",
    "16",
    "--duration",
    "120",
    "-f",
    "json",
]


def _untimed(doc: Any) -> Any:
    """Without where and how the work ran (as bench/headline.py's EXECUTION): the scheduler's
    address, the number of chunks (REMUS: one local batch, 8 on a cluster), timings."""
    if isinstance(doc, dict):
        return {
            k: _untimed(v)
            for k, v in doc.items()
            if "seconds" not in k and k not in ("scheduler", "chunks", "timings")
        }
    if isinstance(doc, list):
        return [_untimed(v) for v in doc]
    return doc


def _same(a: str, b: str) -> str:
    try:
        same = _untimed(json.loads(a)) == _untimed(json.loads(b))
    except ValueError:
        same = a == b
    return "identical output" if same else "OUTPUT DIFFERS"


@contextmanager
def local_cluster(address: str | None) -> Iterator[str]:
    if address is not None:
        yield address
        return
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


def run(quick: bool = False, scheduler: str | None = None) -> list:
    """Rows for bench/run.py (see its docstring)."""
    from _common import Row, whole_process

    rows = []
    gate = ["certify", *GATE, "-f", "json"]
    one, r1 = whole_process(gate)
    two, r2 = whole_process([*gate, "--jobs", "2"])
    rows.append(
        Row(
            f"gate over {len(GATE)} fleet files (`certify`, with simulation)",
            "one process",
            one,
            "`--jobs 2`",
            two,
            f"{_same(r1.stdout, r2.stdout)}, byte for byte: {r1.stdout == r2.stdout}",
        )
    )
    if quick:
        return rows
    cases = [
        ("gate over the fleet files", gate, (one, r1)),
        ("simulate Example 3, 1,000 runs", [*SIMULATE, "-f", "json"], None),
        ("sweep certifying its candidates one by one (constant delay)", SWEEP, None),
        ("16 REMUS 100 runs, 120 s each", REMUS, None),
    ]
    with local_cluster(scheduler) as address:
        where = "a 2-worker LocalCluster" if scheduler is None else scheduler
        for name, args, base in cases:
            t1, o1 = base if base is not None else whole_process(args)
            t2, o2 = whole_process([*args, "--scheduler", address])
            rows.append(
                Row(
                    f"{name} (`--scheduler`)",
                    "one process",
                    t1,
                    f"`--scheduler`: {where}",
                    t2,
                    f"{_same(o1.stdout, o2.stdout)}; time ratio cluster / one process "
                    f"{t2 / t1:.2f}",
                )
            )
    return rows


def main() -> None:
    scheduler = None
    if "--scheduler" in sys.argv:
        scheduler = sys.argv[sys.argv.index("--scheduler") + 1]
    for r in run(quick="--quick" in sys.argv, scheduler=scheduler):
        print(
            f"{r.benchmark}: {r.baseline} {r.baseline_seconds:.2f} s, {r.ours} "
            f"{r.ours_seconds:.2f} s, one process / it {r.ratio:.2f}x  ({r.note})"
        )


if __name__ == "__main__":
    main()
