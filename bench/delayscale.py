"""Benchmark: time-varying delay at fleet scale (issue 12's delay cases), whole process.

Each case reports one whole `auvform certify` process (imports and the confirming simulation
included; peak resident memory of the child): its verdict, method and time, in the row's note.
The timed comparison is the step every approach must take, in the same run: the spectral
radius of every constant-delay mode, naively from the eigenvalues of every full lift Φ_d
(dimension 2n(d_max + 1)), and as auvform gets it, per strongly connected block on the
smallest lift of each delay. The verdict itself has no naive counterpart that finishes: the
common quadratic function on the whole lift costs like (n(d_max + 2))⁶ (docs/theory.md §3,
`auvform.switching.sdp_cost`), hours for the larger cases here.

Cases (gains α = 0.068, β = 0.272, T = 0.2 s, the paper's):

* 64 followers, directed tree and directed chain, delay 0..10 varying (component families);
* 30 followers switching between a tree and a chain, delay 0..4 varying (block-triangular
  assembly of one common quadratic function);
* 5, 8, 20 and 64 followers on an undirected chain, delays 0..10 (T = 0.5 s), 0..3, 0..6,
  0..10: the issue's own cases; the undirected ones are marginal (every constant delay has
  ρ within 10⁻³–10⁻⁵ of 1), and the row says what the verdict was.

One more row times the greedy cycle search (`auvform.switching.greedy_cycle`) that rejects the
20- and 64-follower chains: 2,048 steps on the 64-follower chain's eleven 768-dimensional
modes, applied as dense matrices (the naive way, and auvform's before) against sparse ones.

A third row times the certificate of a long delay interval on a small fleet: the lift's own
common quadratic function (over auvform's SDP budget, so solved with the budget lifted) against
the Lyapunov–Krasovskii functional of `auvform.krasovskii`, both verified on the same modes.

Run: python bench/delayscale.py [--quick]; `bench/run.py` calls `run`. Quick mode (CI) runs the
64-follower tree and the 30-follower switching case only.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

GAINS = "{alpha: 0.068, beta: 0.272, T: %s}"


def _fleet(d: Path, name: str, n: int, tops: list[list[list[int]]], delay: str, T: float) -> Path:
    body = "".join(
        f"  - name: t{k}\n    leader: [1]\n    edges: {edges}\n" for k, edges in enumerate(tops)
    )
    f = d / f"{name}.yaml"
    f.write_text(
        f"version: 1\nname: {name}\nfollowers: {n}\ntopologies:\n{body}"
        f"gains: {GAINS % T}\ndelay: {delay}\n"
    )
    return f


def _tree(n: int) -> list[list[int]]:
    return [[i, i // 2] for i in range(2, n + 1)]


def _dchain(n: int) -> list[list[int]]:
    return [[i + 1, i] for i in range(1, n)]


def _uchain(n: int) -> list[list[int]]:
    return _dchain(n) + [[i, i + 1] for i in range(1, n)]


CASES: list[tuple[str, int, str, float, bool]] = [
    # (name, followers, topology kind, T, in quick mode)
    ("tree64-delay0..10", 64, "tree", 0.2, True),
    ("dchain64-delay0..10", 64, "dchain", 0.2, False),
    ("switch30-delay0..4", 30, "switch", 0.2, True),
    ("uchain5-delay0..10-T0.5", 5, "uchain", 0.5, False),
    ("uchain8-delay0..3", 8, "uchain", 0.2, False),
    ("uchain20-delay0..6", 20, "uchain", 0.2, False),
    ("uchain64-delay0..10", 64, "uchain", 0.2, False),
]


def _delay(name: str) -> str:
    lo, hi = name.split("delay")[1].split("-")[0].split("..")
    return f"{{min: {lo}, max: {hi}, varying: true}}"


def _write(d: Path, name: str, n: int, kind: str, T: float) -> Path:
    tops = {
        "tree": [_tree(n)],
        "dchain": [_dchain(n)],
        "switch": [_tree(n), _dchain(n)],
        "uchain": [_uchain(n)],
    }[kind]
    return _fleet(d, name, n, tops, _delay(name), T)


def naive_lifts(f: Path) -> float:
    """Seconds for the dense eigenvalues of every full lift Φ_d of the fleet (one BLAS thread)."""
    from auvform._threads import single_blas
    from auvform.config import load
    from auvform.spectra import lifted_delay_matrix

    fleet = load(f)
    g, delay = fleet.gains, fleet.delay
    assert delay is not None and g.alpha is not None and g.beta is not None and g.T is not None
    with single_blas():
        t0 = time.perf_counter()
        for top in fleet.topologies:
            for d in delay.values:
                np.linalg.eigvals(lifted_delay_matrix(top, g.alpha, g.beta, g.T, d, delay.max))
        return time.perf_counter() - t0


def structured_lifts(f: Path) -> float:
    """Seconds for the same spectral radii as auvform gets them (one BLAS thread): per strongly
    connected block, on the smallest lift of each delay (`certification.deciders.mode_rho`)."""
    from auvform._threads import single_blas
    from auvform.certification.deciders import mode_rho
    from auvform.certification.modes import Gains3
    from auvform.config import load

    fleet = load(f)
    g, delay = fleet.gains, fleet.delay
    assert delay is not None and g.alpha is not None and g.beta is not None and g.T is not None
    gains = Gains3(g.alpha, g.beta, g.T)
    with single_blas():
        t0 = time.perf_counter()
        for top in fleet.topologies:
            for d in delay.values:
                mode_rho(top, gains, d)
        return time.perf_counter() - t0


def greedy_row() -> Any:
    """2,048 greedy steps on the 64-follower undirected chain, dense modes against sparse."""
    from _common import Row

    import auvform.growth as gr
    import auvform.switching as sw
    from auvform._threads import single_blas
    from auvform.certification.modes import Gains3, build_modes
    from auvform.config import load

    tmp = Path(tempfile.mkdtemp(prefix="auvform-greedy-"))
    try:
        fleet = load(_write(tmp, "uchain64-delay0..10", 64, "uchain", 0.2))
    finally:
        shutil.rmtree(tmp)
    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    mats = [m.matrix for m in build_modes(fleet, Gains3(g.alpha, g.beta, g.T))]
    kw = {"steps": 2048, "starts": 1, "max_work": 1e15}
    with single_blas():
        t0 = time.perf_counter()
        ours = sw.greedy_cycle(mats, **kw)
        t1 = time.perf_counter()
        saved, gr.SPARSE_DENSITY = gr.SPARSE_DENSITY, -1.0  # every mode dense
        try:
            base = sw.greedy_cycle(mats, **kw)
        finally:
            gr.SPARSE_DENSITY = saved
        t2 = time.perf_counter()
    same = "same result" if base == ours else "DIFFERENT results"
    found = (
        f"growth ×{ours[0]:.6f} per step over {len(ours[1])} samples"
        if ours[1]
        else "no cycle settles within 2,048 steps; the search takes 16,384 by default"
    )
    return Row(
        "greedy cycle search, 2,048 steps: 64-follower undirected chain, delay 0..10",
        "dense matrix–vector products (11 modes, N = 768)",
        t2 - t1,
        "sparse modes stacked in one CSR matrix",
        t1 - t0,
        f"{same} ({found})",
    )


KRASOVSKII_FLEET = """\
version: 1
name: pair-delay0..14
followers: 2
topologies:
  - leader: [1, 2]
    edges: [[1, 2], [2, 1]]
gains: {alpha: 0.01, beta: 0.2, T: 0.2}
delay: {min: 0, max: 14, varying: true}
"""


def krasovskii_row() -> Any:
    """Two leader-linked followers with delay 0..14: the lift's own common quadratic function
    (32 dimensions, 15 modes, over auvform's SDP budget, so solved here with the budget lifted)
    against the Lyapunov–Krasovskii functional, both verified on the same modes."""
    from _common import Row
    from scale import certify_process

    import auvform.quadsdp as quadsdp
    from auvform.krasovskii import krasovskii_certificate
    from auvform.spectra import reduced_delay_matrix
    from auvform.topology import Topology

    top = Topology.from_edges("pair", 2, [1, 2], [(1, 2), (2, 1)])
    a, b, T, dm = 0.01, 0.2, 0.2, 14
    mats = [reduced_delay_matrix(top, a, b, T, d, dm) for d in range(dm + 1)]
    t0 = time.perf_counter()
    ours, _ = krasovskii_certificate([top], a, b, T, 0, dm, [1 - 1e-6])
    t1 = time.perf_counter()
    saved, quadsdp.MAX_SDP_COST = quadsdp.MAX_SDP_COST, float("inf")
    try:
        base = quadsdp.quadratic_certificate(mats, [1 - 1e-6])
    finally:
        quadsdp.MAX_SDP_COST = saved
    t2 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="auvform-krasovskii-"))
    try:
        f = tmp / "pair.yaml"
        f.write_text(KRASOVSKII_FLEET)
        secs, rss, doc = certify_process(f)
    finally:
        shutil.rmtree(tmp)

    def said(c: Any) -> str:
        return "none verified" if c is None else f"γ = {c.gamma:.6f}"

    return Row(
        "certificate for delay 0..14 varying: 2 leader-linked followers (α 0.01, β 0.2)",
        "common quadratic function on the whole 32-dim lift (15 LMIs, SDP budget lifted)",
        t2 - t1,
        "Lyapunov–Krasovskii functional (2 LMIs 20 wide), verified on the lift",
        t1 - t0,
        f"lift {said(base)}, functional {said(ours)}; whole `auvform certify` process: "
        f"{doc['verdict']} by {doc['method']} in {secs:.2f} s, peak RSS {rss:.0f} MB",
    )


def run(quick: bool) -> list[Any]:
    from _common import Row
    from scale import certify_process

    rows = [] if quick else [greedy_row(), krasovskii_row()]
    tmp = Path(tempfile.mkdtemp(prefix="auvform-delayscale-"))
    try:
        for name, n, kind, T, in_quick in CASES:
            if quick and not in_quick:
                continue
            f = _write(tmp, name, n, kind, T)
            secs, rss, doc = certify_process(f)
            base = naive_lifts(f)
            conv = doc.get("convergence") or {}
            rate = f", JSR ≤ {conv['rate']:.6f}" if conv.get("rate") else ""
            ours = structured_lifts(f)
            rows.append(
                Row(
                    f"ρ(Φ_d) for every delay: {name} ({n} followers)",
                    "dense eigenvalues of every full lift Φ_d",
                    base,
                    "per strongly connected block, smallest lift per delay",
                    ours,
                    f"whole `auvform certify` process: {doc['verdict']} by {doc['method']}"
                    f"{rate} in {secs:.2f} s, peak RSS {rss:.0f} MB",
                )
            )
    finally:
        shutil.rmtree(tmp)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    for r in run(args.quick):
        print(f"{r.benchmark}\n  baseline: {r.baseline}: {r.baseline_seconds:.2f} s")
        print(f"  auvform:  {r.ours}: {r.ours_seconds:.2f} s   ratio {r.ratio:,.1f}×")
        print(f"  {r.note}")


if __name__ == "__main__":
    main()
