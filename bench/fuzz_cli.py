"""Long grammar-based fuzz run of every command, collecting every failure (no shrinking).

    python bench/fuzz_cli.py 10000 [report.jsonl]

Generates fleet files with the strategies of tests/test_hostile_fuzz.py, runs each through
certify, topology, simulate and sweep (`run_all`), and records each distinct failure (the first
line of the oracle's message) with a sample input, instead of stopping at the first one as the
test does. Prints files/second, the number of files that loaded, and the failures found.
"""

from __future__ import annotations

import base64
import json
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from auvform.config import ConfigError, loads  # noqa: E402
from tests.test_hostile_fuzz import cli_options, fleet_file, run_all  # noqa: E402


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "fuzz-failures.jsonl"
    seen: Counter[str] = Counter()
    stats = Counter()
    tmp = Path(tempfile.mkdtemp(prefix="auvform-fuzz-"))
    t0 = time.perf_counter()

    @settings(
        max_examples=n,
        deadline=None,
        database=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(fleet_file(), st.sampled_from(["text", "json", "github", "junit"]), cli_options())
    def one(data: bytes, fmt: str, opts: dict[str, list[str]]) -> None:
        stats["files"] += 1
        try:
            loads(data, "f.yaml")
            stats["loaded"] += 1
        except ConfigError:
            pass
        path = tmp / "fleet.yaml"
        path.write_bytes(data)
        try:
            run_all(path, fmt, sweep_certify=False, opts=opts)
        except AssertionError as exc:  # the oracle's verdict: record, keep going
            sig = str(exc).split("\n", 1)[0][:300]
            seen[sig] += 1
            if seen[sig] == 1:
                with out.open("a") as fh:
                    rec = {"failure": str(exc)[:3000], "format": fmt}
                    rec["input_base64"] = base64.b64encode(data).decode()
                    fh.write(json.dumps(rec) + "\n")
        if stats["files"] % 500 == 0:
            dt = time.perf_counter() - t0
            print(
                f"{stats['files']} files in {dt:.0f} s, {len(seen)} distinct failures", flush=True
            )

    one()
    dt = time.perf_counter() - t0
    print(
        f"{stats['files']} files ({stats['loaded']} valid) through certify, topology, simulate, "
        f"sweep in {dt:.0f} s ({stats['files'] / dt:.2f} files/s); "
        f"{sum(seen.values())} failing files, {len(seen)} distinct failures (details in {out})"
    )
    for sig, k in seen.most_common():
        print(f"  {k:5d}  {sig}")


if __name__ == "__main__":
    main()
