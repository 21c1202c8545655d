"""The age model of a delay (``delay.max_increase``) against the paper's arbitrary model.

    python bench/agemodel.py                      # the fleets below, both models, whole processes
    python bench/agemodel.py --study 100          # + random small fleets: how often the verdict changes

Fleets: the 6-follower two-way line of issue 24 (``bench/fleets/line6.yaml``), the paper's
Example 3, the Theorem 2 counterexample and ``examples/age-model.yaml``, each certified by a
whole ``auvform certify --no-simulate -f json`` process under the arbitrary model (the file as
it is, the baseline) and under the age model (``max_increase: 1`` added), in the same run: the
verdict, the bounds on the joint spectral radius, the deciding method, wall seconds and peak
memory of each, and the ratio of the times.

``--study N`` draws N random fleets (2–4 followers, random receive graphs with every follower
reaching the leader, delay ranges of 3–5 values, gains whose constant delays are all stable with
max ρ(Φ_d) in (0.9, 0.9999): the near-marginal fleets where switching matters), certifies each
under both models in process, and counts the pairs of verdicts. A fleet certified under the
arbitrary model is certified under the age model without solving (every age sequence is an
arbitrary one).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

from _common import Row  # noqa: E402

FLEETS = (
    "bench/fleets/line6.yaml",
    "configs/paper-example-3.yaml",
    "examples/theorem2-counterexample.yaml",
    "examples/age-model.yaml",
)

_PEAK = (
    "import resource, subprocess, sys\n"
    "r = subprocess.run(sys.argv[1:], capture_output=True, text=True)\n"
    "sys.stdout.write(r.stdout)\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr)\n"
)


def with_age(text: str, m: int = 1) -> str:
    """The fleet text with ``max_increase: m`` added to its (one-line) delay mapping."""
    lines = text.splitlines()
    for i, ln in enumerate(lines):
        if ln.startswith("delay:") and "max_increase" not in ln:
            lines[i] = ln.rstrip().rstrip("}") + f", max_increase: {m}}}"
    return "\n".join(lines) + "\n"


def certify_process(path: Path) -> dict[str, object]:
    """One whole ``auvform certify`` process: verdict, bounds, method, seconds, peak MiB."""
    args = [sys.executable, "-m", "auvform", "certify", str(path), "--no-simulate", "-f", "json"]
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-c", _PEAK, *args], capture_output=True, text=True, cwd=ROOT
    )
    seconds = time.perf_counter() - t0
    peak = int(r.stderr.strip().splitlines()[-1]) / 1024.0
    res = json.loads(r.stdout)["results"][0]
    sw = [c for c in res["checks"] if c["name"] == "switching"]
    own = [c for c in sw if c.get("delay_model")] or sw  # the age model's own check first
    lower = max((c.get("lower") or 0.0 for c in own), default=None)
    uppers = [c["upper"] for c in sw if c.get("upper") is not None]
    return {
        "verdict": res["verdict"],
        "model": res.get("delay_model"),
        "method": res["method"],
        "lower": lower,
        "upper": min(uppers) if uppers else None,
        "seconds": seconds,
        "peak_mib": peak,
        "witness": (res.get("witness") or {}).get("sequence"),
    }


def fleets_table() -> tuple[list[Row], list[str]]:
    rows, lines = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for rel in FLEETS:
            src = ROOT / rel
            if not src.exists():
                continue
            text = src.read_text()
            arb = Path(tmp) / f"arbitrary-{src.name}"
            age = Path(tmp) / f"age-{src.name}"
            arb.write_text(text.replace("max_increase: 1, ", "").replace(", max_increase: 1", ""))
            age.write_text(with_age(arb.read_text()))
            a, g = certify_process(arb), certify_process(age)
            for name, r in (("arbitrary", a), ("age, max increase 1", g)):

                def num(x: object) -> str:
                    return "—" if x is None else f"{float(x):.6f}"  # type: ignore[arg-type]

                lines.append(
                    f"| {rel} | {name} | {r['verdict']} | {num(r['lower'])} | {num(r['upper'])} "
                    f"| {r['method']} | {r['seconds']:.1f} s | {r['peak_mib']:.0f} MiB |"
                )
            rows.append(
                Row(
                    f"certify {rel}",
                    f"arbitrary model: {a['verdict']}",
                    float(a["seconds"]),  # type: ignore[arg-type]
                    f"age model: {g['verdict']}",
                    float(g["seconds"]),  # type: ignore[arg-type]
                )
            )
    return rows, lines


def run(quick: bool) -> list[Row]:
    """The fleets' rows for `bench/run.py` (the study is left to ``--study``)."""
    rows, _lines = fleets_table()
    return rows[:1] if quick else rows


# --------------------------------------------------------------------------- the study


def _fleet_text(n, b, A, a, be, T, lo, hi, m):  # type: ignore[no-untyped-def]
    edges = [[i + 1, j + 1] for i in range(n) for j in range(n) if A[i, j]]
    leader = [i + 1 for i in range(n) if b[i]]
    d = f"{{min: {lo}, max: {hi}, varying: true" + (f", max_increase: {m}" if m else "") + "}"
    return (
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader: {leader}\n    edges: {edges}\n"
        f"gains: {{alpha: {a}, beta: {be}, T: {T}}}\ndelay: {d}\n"
    )


def study(count: int, seed: int) -> Counter[tuple[str, str]]:
    import numpy as np

    from auvform.certification import CertifyOptions, certify
    from auvform.config import loads
    from auvform.spectra import reduced_delay_matrix, spectral_radius
    from auvform.topology import Topology, unreachable_followers

    rng = np.random.default_rng(seed)
    pairs: Counter[tuple[str, str]] = Counter()
    done = 0
    while done < count:
        n = int(rng.integers(2, 5))
        b = (rng.random(n) < 0.5).astype(float)
        if not b.any():
            b[rng.integers(n)] = 1
        A = (rng.random((n, n)) < 0.5).astype(float)
        np.fill_diagonal(A, 0)
        top = Topology("t", b, A)
        if unreachable_followers(top):
            continue
        lo = int(rng.integers(0, 2))
        hi = lo + int(rng.integers(2, 5))
        T = float(rng.choice([0.2, 0.5, 1.0]))
        a, be = round(float(rng.uniform(0.02, 1.5)), 4), round(float(rng.uniform(0.1, 3.0)), 4)
        rhos = [
            spectral_radius(reduced_delay_matrix(top, a, be, T, d, d)) for d in range(lo, hi + 1)
        ]
        if not 0.9 < max(rhos) < 0.9999:
            continue
        done += 1
        opts = CertifyOptions(simulate=False)
        arb = certify(loads(_fleet_text(n, b, A, a, be, T, lo, hi, None), "r.yaml"), opts)
        if arb.verdict == "certified":
            age_verdict = "certified"
        else:
            age_verdict = certify(
                loads(_fleet_text(n, b, A, a, be, T, lo, hi, 1), "r.yaml"), opts
            ).verdict
        pairs[(arb.verdict, age_verdict)] += 1
        if arb.verdict == "inconclusive" and age_verdict == "certified":
            # the model, or the certificate family? per-node functions over every transition
            # (a graph path-complete for every sequence) would certify the arbitrary model
            from auvform.agemodel import age_problem
            from auvform.graphcert import graph_certificate

            vals = list(range(lo, hi + 1))
            red = [reduced_delay_matrix(top, a, be, T, d, hi) for d in vals]
            every = graph_certificate(age_problem(red, vals, hi - lo))
            if every is not None and every.proven and every.gamma < 1:
                pairs[
                    (
                        "inconclusive",
                        "certified; per-node functions over every transition also certify the arbitrary model",
                    )
                ] += 1
        print(
            f"fleet {done}: n={n} delay {lo}..{hi} α={a} β={be} T={T}: arbitrary {arb.verdict}, "
            f"age {age_verdict}",
            file=sys.stderr,
            flush=True,
        )
    return pairs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=int, default=0, help="random fleets to compare (default none)")
    ap.add_argument("--seed", type=int, default=11)
    ns = ap.parse_args()
    import os

    print(f"load: {os.getloadavg()[0]:.1f} (1 min) on {os.cpu_count()} cores")
    rows, lines = fleets_table()
    print("| fleet | delay model | verdict | lower | upper | method | time | peak memory |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    print("\n".join(lines))
    for r in rows:
        print(
            f"{r.benchmark}: {r.baseline} {r.baseline_seconds:.1f} s, {r.ours} {r.ours_seconds:.1f} s (×{r.ratio:.2f})"
        )
    if ns.study:
        pairs = study(ns.study, ns.seed)
        print(f"\nrandom fleets (seed {ns.seed}): {ns.study}")
        print("| arbitrary model | age model, max increase 1 | fleets |")
        print("| --- | --- | --- |")
        for (a, g), k in sorted(pairs.items()):
            print(f"| {a} | {g} | {k} |")


if __name__ == "__main__":
    main()
