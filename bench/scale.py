"""Benchmark: large fleets on the sparse path (docs/theory.md §8) vs dense eigenvalues.

In one run, each auvform case as a whole `auvform certify` process (imports included, peak
resident memory of the child from `resource.getrusage`):

* a 100,000-follower undirected ring with 1,000 leader links, no delay (issue 12: < 30 s,
  aim < 5 s, < 2 GB);
* a 100,000-follower directed binary tree (leader → follower 1), decided exactly;
* naive baseline: dense `numpy.linalg.eigvals` of M = B + L for the same ring at a smaller n
  (measured), extrapolated to n = 100,000 as O(n³) — clearly labelled as an extrapolation (the
  dense matrix alone would need 80 GB).

Quick mode (CI) uses 20,000 followers and a 1,000-follower baseline. Inputs are generated in a
temporary folder. Run: python bench/scale.py [--quick]; `bench/run.py` calls `run`.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GAINS = "gains: {alpha: 0.25, beta: 0.92, T: 0.2}\n"


def write_ring(d: Path, n: int, leaders: int) -> Path:
    i = np.arange(n)
    rows = np.concatenate([i, i]) + 1
    cols = np.concatenate([(i + 1) % n, (i - 1) % n]) + 1
    np.savetxt(
        d / "ring.csv",
        np.stack([rows, cols], 1),
        fmt="%d",
        delimiter=",",
        header="i,j",
        comments="",
    )
    step = n // leaders
    (d / "ring-leader.txt").write_text("".join(f"{k + 1}\n" for k in range(0, n, step)))
    f = d / "ring.yaml"
    f.write_text(
        f"version: 1\nname: ring\nfollowers: {n}\ntopologies:\n  - leader_file: ring-leader.txt\n"
        f"    edges_file: ring.csv\n{GAINS}"
    )
    return f


def write_tree(d: Path, n: int) -> Path:
    k = np.arange(2, n + 1)
    np.savetxt(d / "tree.csv", np.stack([k, k // 2], 1), fmt="%d", delimiter=",")
    f = d / "tree.yaml"
    f.write_text(
        f"version: 1\nname: tree\nfollowers: {n}\ntopologies:\n  - leader: [1]\n"
        f"    edges_file: tree.csv\n{GAINS}"
    )
    return f


def certify_process(f: Path) -> tuple[float, float, dict[str, Any]]:
    """(wall seconds, peak RSS of this child in MB, the JSON result) of `auvform certify`.

    The peak is the child's own: a small launcher (`/usr/bin/time` where it exists, else a
    fresh Python) starts it, because a child forked from this (large) process would report
    the parent's pages it shared before exec."""
    launcher = (
        ["/usr/bin/time", "-f", "%M"]
        if Path("/usr/bin/time").exists()
        else [
            sys.executable,
            "-c",
            "import resource, subprocess, sys; subprocess.run(sys.argv[1:]); "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr)",
        ]
    )
    t0 = time.perf_counter()
    r = subprocess.run(
        [*launcher, sys.executable, "-m", "auvform", "certify", str(f), "--format", "json", "-q"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    secs = time.perf_counter() - t0
    peak_kb = float(r.stderr.strip().splitlines()[-1])
    doc = json.loads(r.stdout)["results"][0]
    return secs, peak_kb / 1024, doc


def dense_baseline(n: int) -> float:
    """Seconds for numpy's dense eigenvalues of M for the ring at n (what the dense path does)."""
    i = np.arange(n)
    M = np.zeros((n, n))
    M[i, (i + 1) % n] = -1.0
    M[i, (i - 1) % n] = -1.0
    M[i, i] = 2.0
    M[np.arange(0, n, 100), np.arange(0, n, 100)] += 1.0
    from auvform._threads import single_blas

    with single_blas():  # as auvform's own numerics: one BLAS thread, no waiting on a busy core
        t0 = time.perf_counter()
        np.linalg.eigvals(M)
        return time.perf_counter() - t0


def run(quick: bool) -> list[Any]:
    """Rows for `bench/run.py`: the ring and the tree against dense eigenvalues (extrapolated)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from _common import Row

    n = 20_000 if quick else 100_000
    base_n = 1_000 if quick else 3_000
    d = Path(tempfile.mkdtemp(prefix="auvform-scale-"))
    try:
        ring, tree = write_ring(d, n, n // 100), write_tree(d, n)
        t_ring, rss_ring, doc_ring = certify_process(ring)
        t_tree, rss_tree, doc_tree = certify_process(tree)
    finally:
        shutil.rmtree(d)
    t_base = dense_baseline(base_n)
    extrapolated = t_base * (n / base_n) ** 3
    for doc in (doc_ring, doc_tree):
        assert doc["verdict"] == "certified", doc["message"]
    return [
        Row(
            f"certify: {n:,}-follower undirected ring, {n // 100:,} leader links",
            f"dense eigvals of M, {base_n:,} × {base_n:,} measured, × (n/{base_n:,})³ EXTRAPOLATED",
            extrapolated,
            "auvform certify (whole process)",
            t_ring,
            f"{doc_ring['verdict']}, method {doc_ring['method']}, rate "
            f"{doc_ring['convergence']['rate']:.6f}; peak RSS {rss_ring:.0f} MB; dense eigvals "
            f"at n = {base_n:,} took {t_base:.2f} s",
        ),
        Row(
            f"certify: {n:,}-follower directed binary tree",
            "same dense baseline (EXTRAPOLATED; floating-point eigenvalues of a tree are not "
            "even exact)",
            extrapolated,
            "auvform certify (whole process)",
            t_tree,
            f"{doc_tree['verdict']}, method {doc_tree['method']}, rate "
            f"{doc_tree['convergence']['rate']:.6f}; peak RSS {rss_tree:.0f} MB",
        ),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    for r in run(args.quick):
        print(f"{r.benchmark}\n  baseline: {r.baseline}: {r.baseline_seconds:.2f} s")
        print(f"  auvform:  {r.ours}: {r.ours_seconds:.2f} s   ratio {r.ratio:,.0f}×")
        print(f"  {r.note}")
    print(f"({time.perf_counter() - t0:.1f} s in all)")


if __name__ == "__main__":
    main()
