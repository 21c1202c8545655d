"""Grammar-based fuzzing of certificate files against stable and unstable fleets (issue 23).

    python bench/certfuzz.py                     # 10,000 crafted certificates, seed 0
    python bench/certfuzz.py --quick             # 1,000 (what bench/run.py --quick runs)
    python bench/certfuzz.py --count 2000 --seed 7 --jobs 2 --findings /tmp/fuzz-out

Generates cases with tests/certgen.py (auvform's own certificates and witnesses for the pool
fleets, mutated), runs each in a worker process with RLIMIT_AS = 1 GiB and a time bound
(in-process read + verify; every ``--cli-every``-th case also through ``auvform verify``,
every ``--gate-every``-th through ``auvform certify --certificates STORE``), and judges every
verdict with tests/certjudge.py's independent oracle. Prints the counts: cases, verified,
rejected, refused, false VERIFIED, false REJECTED, tracebacks, hangs, max seconds, max RSS.
Writes the first cases of each kind of finding to ``--findings`` (certificate, fleet, how to
run). Exit status 1 when anything was found. Deterministic for a given ``--seed``: case i is
a pure function of (seed, i) and the seeds auvform writes.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tests import certgen as G  # noqa: E402
from tests import certjudge as J  # noqa: E402
from tests import certpool as P  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=None, help="cases (default 10,000; --quick 1,000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="the CI pool and 1,000 cases")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--cli-every", type=int, default=10, help="every k-th case via auvform verify")
    ap.add_argument("--gate-every", type=int, default=50, help="every k-th case via the gate")
    ap.add_argument("--findings", type=Path, default=None, help="folder for failing cases")
    ap.add_argument("--no-search", action="store_true", help="no beam search in the oracle")
    args = ap.parse_args(argv)
    # the judge (exact arithmetic in this process) may never take the machine's memory
    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = 6 << 30
    resource.setrlimit(resource.RLIMIT_AS, (cap if hard < 0 else min(cap, hard), hard))
    count = args.count if args.count is not None else (1000 if args.quick else 10_000)
    work = Path(tempfile.mkdtemp(prefix="certfuzz-"))
    t0 = time.perf_counter()
    seeds = P.make_seeds(args.quick, work / "seeds")
    judge = J.Judge(seeds, search=not args.no_search)
    for f in G.POOL:  # the oracle must decide every pool fleet as labelled
        if args.quick and not f.quick:
            continue
        got = judge.truth(J.pool_spec(f.name)).status
        if got != f.truth:
            print(f"oracle: {f.name} is {got}, labelled {f.truth}", file=sys.stderr)
            return 2
    print(
        f"certfuzz: seed {args.seed}, {count} cases, {len(seeds)} seed certificates of "
        f"{len({s.fleet for s in seeds})} fleets ({time.perf_counter() - t0:.1f} s to make them); "
        f"load average {os.getloadavg()[0]:.1f}",
        flush=True,
    )
    jobs = J.jobs_for(args.seed, count, args.cli_every, args.gate_every)
    rep = J.run(seeds, jobs, work / "run", judge, workers=args.jobs, progress=not args.quick)
    for line in J.summary(rep):
        print(line)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    if rep.findings:
        out = args.findings or work / "findings"
        written = J.dump(rep, seeds, out)
        kinds = sorted({k for k, _, _ in rep.findings})
        print(f"findings: {len(rep.findings)} ({', '.join(kinds)}); first cases in {out}")
        for d in written[:40]:
            print(f"  {d}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
