"""Fuzz the fleet loader and `certify` with arbitrary bytes.

With atheris installed (`pip install atheris`) this is a coverage-guided libFuzzer run:
    python bench/fuzz.py -atheris_runs=100000
Without it, it falls back to a long hypothesis run over random bytes and mutated configs:
    python bench/fuzz.py [examples]
Either way the property is: a fleet file either loads or raises ConfigError with a one-line
message; certify on whatever loads returns a verdict. Any other exception is a bug.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from auvform.certification import CertifyOptions, certify  # noqa: E402
from auvform.config import ConfigError, loads  # noqa: E402

SEEDS = [
    p.read_bytes()
    for p in sorted((ROOT / "configs").glob("*.yaml")) + sorted((ROOT / "examples").glob("*.yaml"))
]


def one_input(data: bytes) -> None:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return
    try:
        fleet = loads(text, "fuzz.yaml")
    except ConfigError as e:
        assert "\n" not in str(e), str(e)
        return
    if fleet.gains.complete():
        r = certify(fleet, CertifyOptions(simulate=False, search_depth=4, product_work=1e8))
        assert r.verdict in ("certified", "rejected", "inconclusive")


def main() -> None:
    try:
        import atheris  # type: ignore[import-not-found]
    except ImportError:
        atheris = None
    if atheris is not None:
        atheris.Setup(sys.argv, one_input)
        atheris.Fuzz()
        return
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000

    @settings(max_examples=n, deadline=None, suppress_health_check=list(HealthCheck))
    @given(
        st.sampled_from(SEEDS),
        st.lists(st.tuples(st.integers(0, 10**6), st.binary(max_size=4)), max_size=6),
        st.binary(max_size=200),
    )
    def run(seed: bytes, edits, noise: bytes) -> None:
        data = bytearray(seed)
        for at, chunk in edits:
            i = at % (len(data) + 1)
            data[i : i + len(chunk)] = chunk
        one_input(bytes(data))
        one_input(noise)

    run()
    print(f"fuzz: {n} examples, no crash")


if __name__ == "__main__":
    main()
