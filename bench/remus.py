"""Benchmark: the REMUS 100 fleet batched over runs (one array step) against a loop over runs.

Runs ``--runs`` Monte-Carlo runs of a fleet file through the guidance layer both ways in the same
process, checks that they agree (same seeds, same errors to rounding), and prints the wall times
and their ratio. The per-run loop is the naive baseline: `simulate_guided` called once per run.

    python bench/remus.py configs/paper-example-1.yaml --runs 10 --params prestero-neutral
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from auvform.config import load
from auvform.plants.guidance import simulate_guided
from auvform.simulate import prepare, spec_from_fleet


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--params", default="prestero-neutral")
    ap.add_argument("--duration", type=float, default=None)
    a = ap.parse_args()
    fleet = load(a.file)
    spec = spec_from_fleet(fleet, runs=a.runs, duration=a.duration)
    t0 = time.perf_counter()
    batch = simulate_guided(fleet, spec, a.params)
    t_batch = time.perf_counter() - t0
    # the baseline: one run at a time, each with the initial state its seed gives in the batch
    x0 = prepare(fleet, spec).x0
    t0 = time.perf_counter()
    errs = []
    for r in range(a.runs):
        one = replace(spec, runs=1, initial=tuple(tuple(map(float, p[:3])) for p in x0[r]))
        errs.append(simulate_guided(fleet, one, a.params).error[0])
    t_loop = time.perf_counter() - t0
    diff = float(np.nanmax(np.abs(np.array(errs) - batch.error)))
    print(f"{a.runs} runs of {a.file} ({a.params}), {batch.error.shape[1] - 1} samples")
    print(f"  batched (one array step for all runs): {t_batch:8.2f} s")
    print(f"  per-run loop (baseline):               {t_loop:8.2f} s")
    print(f"  ratio: {t_loop / t_batch:.1f}x   largest error difference: {diff:.2e} m")


if __name__ == "__main__":
    main()
