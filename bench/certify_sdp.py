"""Benchmark: certify the paper's Example 3 (four delay modes) — plain SDP vs auvform.

Plain formulation: the common quadratic Lyapunov SDP on the full lifted matrices Φ_d
(40 × 40 for 4 followers and d_max = 4), cvxpy + Clarabel, P ⪰ I, P ⪯ tI, Φ_dᵀ P Φ_d ⪯ γ² P with
γ = 0.999, minimize t. auvform: the whole `auvform certify` process (imports included) on the
same file, which works on the reduced invariant lift (24 × 24) in preconditioned coordinates.

Run: python bench/certify_sdp.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))


def plain() -> tuple[float, float]:
    import cvxpy as cp

    from auvform.config import load
    from auvform.spectra import lifted_delay_matrix
    from auvform.switching import verify_quadratic_certificate

    fleet = load(ROOT / "configs" / "paper-example-3.yaml")
    g, top = fleet.gains, fleet.topologies[0]
    mats = [lifted_delay_matrix(top, g.alpha, g.beta, g.T, d, 4) for d in range(1, 5)]
    N = mats[0].shape[0]
    t0 = time.perf_counter()
    P = cp.Variable((N, N), symmetric=True)
    t = cp.Variable()
    gamma = 0.999
    cons = [P >> np.eye(N), P << t * np.eye(N)] + [gamma**2 * P - A.T @ P @ A >> 0 for A in mats]
    cp.Problem(cp.Minimize(t), cons).solve(solver=cp.CLARABEL)
    secs = time.perf_counter() - t0
    cert = verify_quadratic_certificate(P.value, mats)
    return secs, (cert.gamma if cert else float("nan"))


def ours(repeat: int = 3) -> float:
    from _common import whole_process

    secs, r = whole_process(
        ["certify", str(ROOT / "configs" / "paper-example-3.yaml"), "--no-simulate"], repeat=repeat
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return secs


def run(quick: bool = False) -> list:
    """Rows for bench/run.py (see its docstring)."""
    from _common import Row

    if quick:  # the plain 40 × 40 SDP alone takes 15 s or more: full runs only
        print("bench/certify_sdp.py: skipped with --quick", file=sys.stderr)
        return []
    ours_s = ours(3)
    plain_s, plain_gamma = plain()
    return [
        Row(
            "certify Example 3 (4 delay modes, common Lyapunov function)",
            "cvxpy/Clarabel SDP on the full 40 × 40 lifts (solve only)",
            plain_s,
            "`auvform certify --no-simulate` (whole process)" + ("" if quick else ", best of 3"),
            ours_s,
            f"plain SDP's verified γ = {plain_gamma:.6f}",
        )
    ]


def main() -> None:
    (r,) = run(quick="--quick" in sys.argv)
    print(f"{r.baseline}: {r.baseline_seconds:7.2f} s  ({r.note})")
    print(f"{r.ours}: {r.ours_seconds:7.2f} s")
    print(f"ratio plain / auvform: {r.ratio:.1f}x")


if __name__ == "__main__":
    main()
