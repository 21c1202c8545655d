"""Adversarial run: ≥ 1,000 generated fleets, auvform's verdicts judged by tests/oracle.py.

    python bench/adversarial.py                      # 1,000 fleets, seed 0, this checkout
    python bench/adversarial.py --count 2000 --jobs 2 --seed 5
    python bench/adversarial.py --auvform /work/main # judge another checkout's auvform
    python bench/adversarial.py --show 3 --json out.json

Prints the counts table (cases, certified, rejected, inconclusive, wrong by kind, notes), the
same per family, the time spent in auvform and in the oracle, and for every kind of wrong
verdict the first ``--show`` failing fleets as YAML (ready to paste into a file). Exit status 1
when any verdict is wrong, so CI can run it. Deterministic for a given ``--seed`` as far as the
oracle goes; auvform's own verdicts depend on its budgets (see docs/adversarial.md).
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _load_oracle() -> ModuleType:
    """tests/oracle.py by path: another checkout's ``tests`` package must not shadow it."""
    spec = importlib.util.spec_from_file_location(
        "adversarial_oracle", ROOT / "tests" / "oracle.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["adversarial_oracle"] = mod
    spec.loader.exec_module(mod)
    return mod


O: Any = None


def _init(auvform_path: str | None) -> None:
    global O
    if auvform_path:
        sys.path.insert(0, str(Path(auvform_path).resolve()))
    elif str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    O = _load_oracle()


def _one(args: tuple[Any, int, int, dict[str, Any]]) -> Any:
    item, seed, max_chain, options = args
    return O.examine(O.build(item, seed, max_chain), options)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--max-chain", type=int, default=128)
    ap.add_argument("--show", type=int, default=2, help="failing fleets printed per kind")
    ap.add_argument("--auvform", default=None, help="checkout whose auvform is judged")
    ap.add_argument("--json", default=None, help="write every outcome here")
    ap.add_argument("--family", default=None, help="only this generator family")
    a = ap.parse_args(argv)
    _init(a.auvform)
    import auvform

    items = O.plan(a.count, a.seed)
    if a.family:
        items = [it for it in items if it[0] == a.family]
    print(f"auvform {getattr(auvform, '__version__', '?')} from {Path(auvform.__file__).parent}")
    print(f"{len(items)} fleets, seed {a.seed}, {a.jobs} job(s)", flush=True)
    t0 = time.perf_counter()
    work = [(it, a.seed, a.max_chain, {}) for it in items]
    if a.jobs > 1:
        with ProcessPoolExecutor(a.jobs, initializer=_init, initargs=(a.auvform,)) as ex:
            outs = list(ex.map(_one, work, chunksize=2))
    else:
        outs = [_one(w) for w in work]
    wall = time.perf_counter() - t0
    report(outs, wall, a.show)
    if a.json:
        Path(a.json).write_text(
            json.dumps(
                [
                    {
                        "name": o.spec.name,
                        "family": o.spec.family,
                        "verdict": o.verdict,
                        "message": o.message,
                        "witness": o.witness,
                        "findings": [[f.kind, f.detail] for f in o.findings],
                        "yaml": o.spec.to_yaml(),
                        "seconds": o.seconds,
                    }
                    for o in outs
                ],
                indent=1,
                default=str,
            )
        )
    return 1 if any(f.kind in O.KINDS for o in outs for f in o.findings) else 0


def report(outs: list[Any], wall: float, show: int) -> None:
    cols = ["cases", "certified", "rejected", "inconclusive", *O.KINDS, "wrong", *O.NOTES]

    def row(group: list[Any]) -> list[int]:
        v = collections.Counter(o.verdict for o in group)
        k = collections.Counter(f.kind for o in group for f in set(o.findings))
        kinds = collections.Counter()
        for o in group:  # count fleets, not findings
            for kind in {f.kind for f in o.findings}:
                kinds[kind] += 1
        wrong = sum(1 for o in group if any(f.kind in O.KINDS for f in o.findings))
        del k
        return [
            len(group),
            v["certified"],
            v["rejected"],
            v["inconclusive"],
            *[kinds[x] for x in O.KINDS],
            wrong,
            *[kinds[x] for x in O.NOTES],
        ]

    fams = sorted({o.spec.family for o in outs})
    rows = [("all", row(outs))] + [(f, row([o for o in outs if o.spec.family == f])) for f in fams]
    w = [max(len(c), 6) for c in cols]
    print()
    print(f"{'':10} " + " ".join(c.rjust(x) for c, x in zip(cols, w)))
    for name, r in rows:
        print(f"{name:10} " + " ".join(str(v).rjust(x) for v, x in zip(r, w)))
    t_a = sum(o.seconds for o in outs)
    t_o = sum(o.oracle_seconds for o in outs)
    slow = max(outs, key=lambda o: o.seconds) if outs else None
    print(
        f"\nwall {wall:.1f} s; auvform {t_a:.1f} s (slowest {slow.seconds:.1f} s: {slow.spec.name}); "
        f"oracle {t_o:.1f} s"
        if slow
        else ""
    )
    for kind in (*O.KINDS, "missed-witness"):
        bad = [o for o in outs if any(f.kind == kind for f in o.findings)]
        if not bad:
            continue
        print(f"\n=== {kind}: {len(bad)} fleet(s); the first {min(show, len(bad))}:")
        for o in bad[:show]:
            f = next(f for f in o.findings if f.kind == kind)
            print(f"--- {o.spec.name}: auvform says {o.verdict}: {o.message[:300]}")
            print(f"    {f.detail[:400]}")
            print(o.spec.to_yaml())


if __name__ == "__main__":
    sys.exit(main())
