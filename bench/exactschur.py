"""Benchmark: an 80-state exact-schur record (a 40-follower directed acyclic graph, no delay).

In one run, in process, best of --repeat:

* `certify(simulate=False)`, and the same followed by `auvform.gate.save_certificate` (which
  verifies the record before writing it): the cost of ``--save-certificate``;
* the whole command, ``auvform certify FILE`` against ``auvform certify FILE
  --save-certificate OUT`` (a fresh process each, imports included; with the confirming
  simulation and with ``--no-simulate``): the ratio issue 25 bounds by 2;
* `verify_certificate` of the stored record as shipped (roots isolated in arb balls,
  `auvform.verify.roots_inside`, the Schur–Cohn recursion only where a ball straddles the
  circle), with the recursion alone (fraction-free, in flint integers:
  `auvform.verify.schur_stable`), and the naive baseline: the recursion in `fractions.Fraction`,
  made monic at each step (the implementation before issue 25). The mode builder is the
  current one in all three rows.

Run: python bench/exactschur.py [--repeat 3]. Prints the load (os.getloadavg) beside the times.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
from _common import whole_process  # noqa: E402


def dag_fleet(n: int = 40, seed: int = 40) -> str:
    """A random directed acyclic receive graph: follower i hears 1–3 earlier followers."""
    rng = np.random.default_rng(seed)
    edges = []
    for i in range(1, n):
        for j in rng.choice(i, size=min(i, int(rng.integers(1, 4))), replace=False):
            edges.append([i + 1, int(j) + 1])
    leader = sorted([1, *(int(x) + 1 for x in rng.choice(np.arange(1, n), 5, replace=False))])
    return (
        f"version: 1\nname: dag{n}\nfollowers: {n}\ntopologies:\n  - leader: {leader}\n"
        f"    edges: {edges}\ngains: {{alpha: 0.25, beta: 0.6, T: 0.2}}\n"
    )


def fraction_schur_stable(coeffs: Sequence[Fraction], radius: Fraction = Fraction(1)) -> bool:
    """The naive baseline: Schur–Cohn in Fractions, monic at each step (lowest degree first)."""
    c = [Fraction(x) * radius**k for k, x in enumerate(coeffs)]
    while c and c[-1] == 0:
        c.pop()
    if not c:
        return False
    while len(c) > 1:
        lead, const = c[-1], c[0]
        if abs(const) >= abs(lead):
            return False
        N = len(c) - 1
        c = [lead * c[k + 1] - const * c[N - k - 1] for k in range(N)]
        top = c[-1]
        c = [x / top for x in c]
    return True


def best(repeat: int, f: Callable[[], Any]) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    import auvform.verify as verify
    from auvform.certificate import fleet_data, read
    from auvform.certification import CertifyOptions, certify
    from auvform.config import loads
    from auvform.gate import save_certificate

    fleet = loads(dag_fleet(), "dag40.yaml")
    opt = CertifyOptions(simulate=False)
    load0 = os.getloadavg()[0]
    t_cert, result = best(args.repeat, lambda: certify(fleet, opt))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "dag40.json"

        def certify_and_save() -> bool:
            r = certify(fleet, opt)
            return save_certificate(r, fleet, path)[0]

        t_save, written = best(args.repeat, certify_and_save)
        assert written, "the certificate was not written"
        cert = read(path)
        kinds = [r.kind for r in cert.records]
        data = fleet_data(fleet)
        t_fast, vr = best(args.repeat, lambda: verify.verify_certificate(cert, data))
        assert vr.verified
        flint_schur, isolate = verify.schur_stable, verify.roots_inside
        verify.roots_inside = lambda p, radius=Fraction(1): None  # type: ignore[assignment]
        try:
            t_int, vi = best(args.repeat, lambda: verify.verify_certificate(cert, data))
            verify.schur_stable = fraction_schur_stable  # type: ignore[assignment]
            t_naive, vn = best(1, lambda: verify.verify_certificate(cert, data))
        finally:
            verify.schur_stable, verify.roots_inside = flint_schur, isolate
        assert vn.verified and vi.verified
        yaml_path = Path(tmp) / "dag40.yaml"
        yaml_path.write_text(dag_fleet())
        cli: list[tuple[str, float, float]] = []
        for label, extra in (("simulation on", []), ("--no-simulate", ["--no-simulate"])):
            base = ["certify", str(yaml_path), "-q", *extra]
            t_plain, r0 = whole_process(base, args.repeat)
            t_out, r1 = whole_process([*base, "--save-certificate", str(path)], args.repeat)
            assert r0.returncode == 0 and r1.returncode == 0, (r0.stderr, r1.stderr)
            cli.append((label, t_plain, t_out))
    load1 = os.getloadavg()[0]
    print(f"load average {load0:.2f} → {load1:.2f} (2 cores shared)")
    print(f"fleet: 40-follower DAG, records {kinds}, verdict {result.verdict} ({result.method})")
    print(f"certify (no simulation)                  {t_cert:8.2f} s")
    print(f"certify + save (verifies the record)     {t_save:8.2f} s   ×{t_save / t_cert:.2f}")
    for label, t_plain, t_out in cli:
        print(f"auvform certify, {label:<14}          {t_plain:8.2f} s")
        print(f"  … --save-certificate                   {t_out:8.2f} s   ×{t_out / t_plain:.2f}")
    print(f"verify, Schur–Cohn in Fractions (naive)  {t_naive:8.2f} s")
    print(
        f"verify, Schur–Cohn in flint integers     {t_int:8.2f} s   ×{t_naive / t_int:.1f} faster"
    )
    print(
        f"verify, arb isolation first (shipped)    {t_fast:8.2f} s   ×{t_naive / t_fast:.1f} faster"
    )
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
