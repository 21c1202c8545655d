"""Benchmark: the gate re-verifying stored certificates vs solving again (docs/certificates.md).

In one run, each as a whole `auvform certify` process (imports included), best of --repeat:

* naive baseline: `auvform certify configs/` (solve every file; with and without simulation);
* fast path: `auvform certify configs/ --certificates STORE` on an unchanged tree (reuse);
* process floor: `auvform --version` (interpreter + imports, no work).

Then in-process: `verify_certificate` on Example 3 (exact arithmetic, and the rigorous
floating-point path) vs `certify(..., simulate=False)`, the solve it replaces.

Run: python bench/verify.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"


def run(*args: str) -> float:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "auvform", *args], capture_output=True, text=True)
    secs = time.perf_counter() - t0
    assert r.returncode == 0, r.stdout + r.stderr
    return secs


def best(repeat: int, *args: str) -> float:
    return min(run(*args) for _ in range(repeat))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    store = Path(tempfile.mkdtemp(prefix="auvform-certs-"))
    try:
        first = run("certify", str(CONFIGS), "--certificates", str(store))
        solve_sim = best(a.repeat, "certify", str(CONFIGS))
        solve = best(a.repeat, "certify", str(CONFIGS), "--no-simulate")
        reuse = best(a.repeat, "certify", str(CONFIGS), "--certificates", str(store))
        floor = best(a.repeat, "--version")
    finally:
        shutil.rmtree(store)
    print(
        f"whole process, {len(list(CONFIGS.glob('*.yaml')))} files in configs/ (best of {a.repeat}):"
    )
    print(f"  first gate run (solve + write)       {first:7.3f} s")
    print(f"  baseline: solve, simulate             {solve_sim:7.3f} s")
    print(f"  baseline: solve, --no-simulate        {solve:7.3f} s")
    print(f"  gate: reuse stored certificates       {reuse:7.3f} s")
    print(f"  floor: auvform --version              {floor:7.3f} s")
    print(f"  speed-up vs solve+simulate  ×{solve_sim / reuse:.1f}")
    print(f"  speed-up vs solve           ×{solve / reuse:.1f}")
    print(f"  reuse above the process floor: {reuse - floor:.3f} s")

    import auvform.verify as V
    from auvform.certificate import certificate_from_result, fleet_data
    from auvform.certify import CertifyOptions, certify
    from auvform.config import load

    fleet = load(CONFIGS / "paper-example-3.yaml")
    t0 = time.perf_counter()
    result = certify(fleet, CertifyOptions(simulate=False))
    t_solve = time.perf_counter() - t0
    cert = certificate_from_result(result, fleet)
    assert cert is not None
    data = fleet_data(fleet)
    V.verify_certificate(cert, data)  # warm: flint import
    t0 = time.perf_counter()
    for _ in range(10):
        v = V.verify_certificate(cert, data)
    t_exact = (time.perf_counter() - t0) / 10
    assert v.verified and v.method == "exact"
    V.EXACT_MAX_DIMENSION = 0
    t0 = time.perf_counter()
    for _ in range(10):
        v = V.verify_certificate(cert, data)
    t_float = (time.perf_counter() - t0) / 10
    assert v.verified and v.method == "interval"
    print("in-process, Example 3 (4 modes of 24×24):")
    print(f"  solve (certify, no simulation)   {t_solve:8.4f} s")
    print(f"  verify, exact rationals          {t_exact:8.4f} s   ×{t_solve / t_exact:.0f} faster")
    print(f"  verify, rigorous floating point  {t_float:8.4f} s   ×{t_solve / t_float:.0f} faster")


if __name__ == "__main__":
    main()
