"""Benchmark: the gate re-verifying stored certificates vs solving again (docs/certificates.md).

In one run, each as a whole `auvform certify` process (imports included), best of --repeat:

* naive baseline: `auvform certify configs/` (solve every file; with and without simulation);
* fast path: `auvform certify configs/ --certificates STORE` on an unchanged tree (reuse);
* process floor: `auvform --version` (interpreter + imports, no work);
* `auvform verify` of Example 3's certificate.

Then in-process: `verify_certificate` on Example 3 (exact arithmetic, and the rigorous
floating-point path) vs `certify(..., simulate=False)`, the solve it replaces.

Run: python bench/verify.py [--repeat 3]; `bench/run.py` calls `run` (two rows).
"""

from __future__ import annotations

import argparse
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"


def timed(*args: str) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the child) for one whole process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "auvform", *args], capture_output=True, text=True)
    secs = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert r.returncode == 0, r.stdout + r.stderr
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return secs, cpu


def best(repeat: int, *args: str) -> tuple[float, float]:
    runs = [timed(*args) for _ in range(repeat)]
    return min(w for w, _ in runs), min(c for _, c in runs)


def run(quick: bool) -> list[Any]:
    """Rows for `bench/run.py`: the gate's reuse vs solving configs/ (whole processes, no
    simulation), and verifying Example 3's stored certificate vs solving it (in process)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from _common import Row

    from auvform.certificate import fleet_data, read
    from auvform.certification import CertifyOptions, certify
    from auvform.config import load
    from auvform.verify import verify_certificate

    repeat = 1 if quick else 3
    store = Path(tempfile.mkdtemp(prefix="auvform-certs-"))
    try:
        timed("certify", str(CONFIGS), "--certificates", str(store), "--no-simulate")
        solve = best(repeat, "certify", str(CONFIGS), "--no-simulate")
        reuse = best(repeat, "certify", str(CONFIGS), "--certificates", str(store))
    finally:
        shutil.rmtree(store)
    fleet = load(CONFIGS / "paper-example-3.yaml")
    t0 = time.perf_counter()
    certify(fleet, CertifyOptions(simulate=False))
    t_solve = time.perf_counter() - t0
    cert, data = read(ROOT / "certs" / "paper-example-3.cert.json"), fleet_data(fleet)
    verify_certificate(cert, data)  # warm: flint import
    t0 = time.perf_counter()
    for _ in range(5):
        assert verify_certificate(cert, data).verified
    t_verify = (time.perf_counter() - t0) / 5
    return [
        Row(
            "gate: configs/ with stored certificates",
            "auvform certify configs/ --no-simulate (solve)",
            solve[0],
            "auvform certify configs/ --certificates STORE (reuse)",
            reuse[0],
            f"whole processes, best of {repeat}; CPU {solve[1]:.2f} s vs {reuse[1]:.2f} s",
        ),
        Row(
            "verify Example 3's certificate",
            "certify(..., simulate=False)",
            t_solve,
            "verify_certificate (exact)",
            t_verify,
            "in process, 4 modes of 24×24",
        ),
    ]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    store = Path(tempfile.mkdtemp(prefix="auvform-certs-"))
    try:
        first = timed("certify", str(CONFIGS), "--certificates", str(store))
        solve_sim = best(a.repeat, "certify", str(CONFIGS))
        solve = best(a.repeat, "certify", str(CONFIGS), "--no-simulate")
        reuse = best(a.repeat, "certify", str(CONFIGS), "--certificates", str(store))
        floor = best(a.repeat, "--version")
        ex3 = [str(store / "paper-example-3.cert.json"), str(CONFIGS / "paper-example-3.yaml")]
        verify = best(a.repeat, "verify", *ex3)
    finally:
        shutil.rmtree(store)
    n = len(list(CONFIGS.glob("*.yaml")))
    print(f"whole process, {n} files in configs/ (best of {a.repeat}; wall s, CPU s):")
    rows = [
        ("first gate run (solve + write)", first),
        ("baseline: solve, simulate", solve_sim),
        ("baseline: solve, --no-simulate", solve),
        ("gate: reuse stored certificates", reuse),
        ("floor: auvform --version", floor),
        ("auvform verify (Example 3)", verify),
    ]
    for label, (w, c) in rows:
        print(f"  {label:<36} {w:7.3f}  {c:7.3f}")
    for label, (w, c) in rows[1:3]:
        print(f"  speed-up vs {label[10:]:<22} ×{w / reuse[0]:.1f} wall, ×{c / reuse[1]:.1f} CPU")
    print(
        f"  reuse above the process floor: {reuse[0] - floor[0]:.3f} s wall, "
        f"{reuse[1] - floor[1]:.3f} s CPU"
    )

    import auvform.verify as V
    from auvform.certbuild import certificate_from_result
    from auvform.certificate import fleet_data
    from auvform.certification import CertifyOptions, certify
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
