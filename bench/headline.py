"""Benchmark: the headline commands of issue 27, whole ``auvform`` processes, in one run.

Every row runs a naive baseline and auvform in the same run and prints their ratio, the goal
and whether it is met, the wall *and* CPU seconds (best of ``--repeat`` by wall time; CPU is the
child process's user + system time from ``getrusage``) and the 1-minute load average sampled just
before the measurement. On a shared machine the wall time of a process is roughly its CPU time
times (load / cores) when the load exceeds the cores: judge a goal on a loaded machine by the CPU
column, and re-run on a quiet one (``uptime`` below 1) for the wall column.

(a) ``auvform certify`` of a copy of configs/paper-example-3.yaml in a temporary folder (so no
    stored certificate under certs/ is read), with its confirming simulation; goal < 1.5 s.
    Baseline: the same whole process with `auvform.switching.cheap_certificate` disabled (the
    dense SDP on the whole 24-dimensional lift, as before issue 27). Both must say certified.
(b) ``auvform simulate configs/paper-example-3.yaml --runs 1000``; goal < 1 s. Baseline: the
    same simulation kernel called once per run (``prepare`` of run r alone, then the core), on
    a sample of runs scaled to 1,000 (it is linear in the runs), in this process (no imports
    counted: in its favour). The sampled runs' errors must equal the 1,000-run ones bit for bit.
(c) ``auvform sweep --delay 1:4`` (its default 4,800-point grid, certifying the best point);
    goal < 2.5 s. Baseline: ``eigvals`` of the four full lifts Φ_d per grid point (a sample,
    scaled), grid evaluation only — without the certification auvform's time includes.
(d) the no-delay grid kernel (``sweep(keep_arrays=False)``: counts and best points of a
    10⁶-point grid, in process) against one ``eigvals`` of (10) per point (sampled, scaled);
    goal ≥ 6,000×.
(e) beyond one process: one process against ``certify --jobs 2`` and against a 2-worker
    ``distributed.LocalCluster`` (``--scheduler``) for a gate over every shipped fleet file
    (copies in a temporary folder: solved, not read from certs/; its REMUS vehicle file is
    about three quarters of the work, which bounds what two workers can gain), a gate over 12
    variants of Example 3 (files of similar cost, as in a real gate), a sweep certifying its
    candidates one by one (constant delay) and 16 REMUS 100 runs (``simulate --plant
    remus100 --runs 16``); goal ≤ 0.6× the one-process wall time. ``sweep`` and ``simulate``
    have no ``--jobs`` (their one-process kernels already use every free core), so those rows
    have no ``--jobs`` column. The JSON of every distributed run must equal the one-process
    JSON but for where and how it ran (`EXECUTION`: the scheduler's address, the number of
    chunks, timings): the script fails (exit 1) and names the first difference if not. The
    cluster's workers are separate processes: the CPU column counts the client process only.
    ``--scheduler tcp://HOST:8786`` times an existing cluster instead (``dask scheduler`` on
    one machine, ``dask worker tcp://HOST:8786`` on each worker machine, the same auvform
    installed everywhere).

First the script byte-compiles auvform/ (`compile_bytecode`: with ``PYTHONDONTWRITEBYTECODE``
set, as on this machine, every process would otherwise compile all of auvform from source, a
cost no installed copy pays); ``--no-compile`` skips that (bytecode already in __pycache__ is
still read: delete it to time compiling from source).

A missed goal is reported (``MISSED``), never an error: the exit code is 1 only when an answer
differs (a verdict, a JSON document) or a command fails.

    python bench/headline.py                  # everything (several minutes on 2 cores)
    python bench/headline.py --quick          # (a), (b), (d) once, smaller samples (< 30 s quiet)
    python bench/headline.py --only a,c --repeat 5
    python bench/headline.py --only e --scheduler tcp://HOST:8786

``python bench/run.py`` appends this script's output to its report (``--quick`` there runs the
quick profile here). ``--doc docs/benchmarks.md`` writes the output into that file's
``## bench/headline.py`` section.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

EX3 = ROOT / "configs" / "paper-example-3.yaml"
# `auvform` with the cheapest-certificate step switched off: analyze_switching looks the
# function up in its module at call time, so this reaches the dense SDP exactly as before it
NO_CHEAP = (
    "import sys\n"
    "import auvform.switching as s\n"
    "s.cheap_certificate = lambda *a, **k: None\n"
    "from auvform.cli import main\n"
    "sys.argv[0] = 'auvform'\n"
    "main()\n"
)
SWEEP_CERTIFYING = [
    "sweep",
    str(ROOT / "configs" / "paper-example-2.yaml"),
    "--delay",
    "1:3",
    "--constant",
    "--alpha",
    "0.3:0.5:40",
    "--beta",
    "0.05:0.3:40",
    "--T",
    "0.2",
    "--top",
    "8",
    "-f",
    "json",
]
REMUS = [
    "simulate",
    str(ROOT / "configs" / "paper-example-1.yaml"),
    "--plant",
    "remus100",
    "--runs",
    "16",
    "-f",
    "json",
]


@dataclass(frozen=True)
class Timed:
    """One measured process (the best of its repeats by wall time)."""

    wall: float
    cpu: float
    load: float  # 1-minute load average just before the best repeat
    stdout: str
    stderr: str
    returncode: int


def load_now() -> float:
    return os.getloadavg()[0]


def timed(
    cmd: list[str], repeat: int = 1, cwd: Path = ROOT, env: dict[str, str] | None = None
) -> Timed:
    """Best of ``repeat`` runs of ``cmd`` by wall time, with that run's CPU and load."""
    best: Timed | None = None
    for _ in range(repeat):
        load = load_now()
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run(
            cmd, capture_output=True, text=True, cwd=cwd, env=None if env is None else env
        )
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        got = Timed(wall, cpu, load, r.stdout, r.stderr, r.returncode)
        if best is None or got.wall < best.wall:
            best = got
    assert best is not None
    return best


def auvform(args: list[str], repeat: int = 1) -> Timed:
    """``python -m auvform ARGS``, a whole process (imports included)."""
    return timed([sys.executable, "-m", "auvform", *args], repeat)


def in_process(fn: Callable[[], Any], repeat: int = 1) -> tuple[Timed, Any]:
    best: Timed | None = None
    value = None
    for _ in range(repeat):
        load = load_now()
        c0, t0 = time.process_time(), time.perf_counter()
        value = fn()
        got = Timed(time.perf_counter() - t0, time.process_time() - c0, load, "", "", 0)
        if best is None or got.wall < best.wall:
            best = got
    assert best is not None
    return best, value


class Failure(Exception):
    """An answer differs or a command failed: the benchmark's numbers would mean nothing."""


def _check(ok: bool, what: str, t: Timed | None = None) -> None:
    if not ok:
        tail = "" if t is None else f"\n--- stderr:\n{t.stderr[-2000:]}"
        raise Failure(what + tail)


EXECUTION = ("scheduler", "chunks", "timings")
"""JSON keys that say where and how the work ran, not what it found: the scheduler's address,
how many chunks the runs were cut into (``simulate --plant remus100`` runs one batch locally
and 8 chunks on a cluster), wall-clock timings. Everything else must be identical."""


def _untimed(doc: Any) -> Any:
    """The JSON without the `EXECUTION` keys and wall-clock ``*seconds*`` fields."""
    if isinstance(doc, dict):
        return {k: _untimed(v) for k, v in doc.items() if "seconds" not in k and k not in EXECUTION}
    if isinstance(doc, list):
        return [_untimed(v) for v in doc]
    return doc


def first_difference(a: Any, b: Any, path: str = "") -> str | None:
    """Where two JSON documents first differ (a path and both values), or None."""
    if type(a) is not type(b):
        return f"{path or '/'}: {a!r:.120} vs {b!r:.120}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}/{k}: only in the {'second' if k not in a else 'first'}"
            got = first_difference(a[k], b[k], f"{path}/{k}")
            if got is not None:
                return got
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            got = first_difference(x, y, f"{path}[{i}]")
            if got is not None:
                return got
        return None
    return None if a == b else f"{path or '/'}: {a!r:.120} vs {b!r:.120}"


@dataclass(frozen=True)
class Line:
    """A row of this script: the baseline, auvform, the goal and its verdict."""

    key: str
    benchmark: str
    baseline: str
    base: Timed
    ours_name: str
    ours: Timed
    goal: str
    met: bool
    note: str = ""

    @property
    def ratio(self) -> float:
        return self.base.wall / self.ours.wall if self.ours.wall > 0 else float("inf")

    @property
    def cpu_ratio(self) -> float:
        return self.base.cpu / self.ours.cpu if self.ours.cpu > 0 else float("inf")

    def text(self) -> str:
        return (
            f"({self.key}) {self.benchmark}\n"
            f"    baseline  {self.baseline}: {_s(self.base)}\n"
            f"    auvform   {self.ours_name}: {_s(self.ours)}\n"
            f"    ratio     {self.ratio:,.1f}x wall, {self.cpu_ratio:,.1f}x CPU (baseline / auvform)\n"
            f"    goal      {self.goal}: {'met' if self.met else 'MISSED'}"
            + (f"\n    note      {self.note}" if self.note else "")
        )


def _s(t: Timed) -> str:
    return f"{t.wall:.3f} s wall, {t.cpu:.3f} s CPU, load {t.load:.2f}"


def _ex3_copy(tmp: Path) -> Path:
    dst = tmp / "paper-example-3.yaml"
    shutil.copyfile(EX3, dst)
    return dst


def row_certify(tmp: Path, repeat: int) -> Line:
    f = str(_ex3_copy(tmp))
    args = ["certify", f, "-f", "json"]
    ours = auvform(args, repeat)
    base = timed([sys.executable, "-c", NO_CHEAP, *args], repeat)
    for t, who in ((ours, "auvform"), (base, "baseline")):
        _check(t.returncode == 0, f"(a) {who}: certify exited {t.returncode}", t)
    v_ours = json.loads(ours.stdout)["results"][0]
    v_base = json.loads(base.stdout)["results"][0]
    _check(v_ours["verdict"] == v_base["verdict"] == "certified", "(a) verdicts differ")
    # the same process with auvform's modules compiled from source (a copy of auvform/ without
    # __pycache__, first on sys.path; nothing is written): what every process paid here before
    # the bytecode was compiled. Other packages keep their installed bytecode.
    src = tmp / "source"
    if not (src / "auvform").exists():
        shutil.copytree(
            ROOT / "auvform", src / "auvform", ignore=shutil.ignore_patterns("__pycache__")
        )
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    source = timed([sys.executable, "-m", "auvform", *args], repeat, cwd=src, env=env)
    _check(source.stdout == ours.stdout, "(a) the output differs when compiled from source")
    return Line(
        "a",
        "`auvform certify` Example 3, no stored certificate, with the confirming simulation",
        "the same process with the cheap certificate off (dense SDP on the 24-dim lift)",
        base,
        "`auvform certify COPY.yaml`",
        ours,
        "< 1.5 s wall",
        ours.wall < 1.5,
        f"both certified; auvform: {v_ours['message']}; the same auvform process compiling "
        f"its modules from source (no bytecode): {_s(source)}",
    )


def _per_run_loop(sample: int) -> tuple[Timed, Any]:
    import numpy as np

    from auvform.config import load
    from auvform.simcore import DIVERGED
    from auvform.simulate import _positions, prepare, spec_from_fleet

    fleet = load(EX3)
    spec = spec_from_fleet(fleet, runs=1000)

    def loop() -> Any:
        errs = []
        for r in range(sample):
            s = prepare(fleet, spec, (r, r + 1))
            errs.append(_positions(fleet, s, DIVERGED, None, None)["error"][0])
        return np.array(errs)

    return in_process(loop)


def row_simulate(repeat: int, sample: int) -> Line:
    import numpy as np

    from auvform.config import load
    from auvform.simcore import DIVERGED
    from auvform.simulate import _positions, prepare, spec_from_fleet

    ours = auvform(["simulate", str(EX3), "--runs", "1000", "-f", "json"], repeat)
    _check(ours.returncode == 0, f"(b) simulate exited {ours.returncode}", ours)
    t, errs = _per_run_loop(sample)
    fleet = load(EX3)
    spec = spec_from_fleet(fleet, runs=1000)
    whole = _positions(fleet, prepare(fleet, spec), DIVERGED, None, None)["error"]
    _check(
        bool(np.array_equal(whole[:sample], errs, equal_nan=True)),
        "(b) the per-run loop's errors differ from the 1,000-run kernel's",
    )
    scale = 1000 / sample
    base = Timed(t.wall * scale, t.cpu * scale, t.load, "", "", 0)
    doc = json.loads(ours.stdout)
    return Line(
        "b",
        "`auvform simulate configs/paper-example-3.yaml --runs 1000` (5,200 steps each)",
        f"the same kernel once per run ({sample} runs, scaled to 1,000; in process, no imports)",
        base,
        "`auvform simulate --runs 1000`",
        ours,
        "< 1 s wall",
        ours.wall < 1.0,
        f"sampled runs' errors equal the batched ones bit for bit; auvform: "
        f"{doc.get('converged_runs')} of {doc.get('runs')} runs converged",
    )


def row_sweep_delay(repeat: int, sample: int) -> Line:
    from bench_sweep import naive_delay_per_point

    from auvform.cli.sweep import _default_fleet
    from auvform.config import Delay, load
    from auvform.sweep import Grid, parse_range

    ours = auvform(["sweep", "--delay", "1:4", "-f", "json"], repeat)
    _check(ours.returncode == 0, f"(c) sweep exited {ours.returncode}", ours)
    doc = json.loads(ours.stdout)
    g = doc["grid"]
    grid = Grid(*(parse_range(f"{a}:{b}:{n}", k) for k, (a, b, n) in g.items()))
    delay = Delay(1, 4, True)
    fleet = load(_default_fleet()).with_delay(delay)
    t, per_point = in_process(lambda: naive_delay_per_point(fleet, grid, delay, sample=sample))
    base = Timed(per_point * grid.points, t.cpu / sample * grid.points, t.load, "", "", 0)
    best = doc["best"]
    return Line(
        "c",
        f"`auvform sweep --delay 1:4` ({grid.points:,} points, best point certified)",
        f"`eigvals` of the 4 full lifts per point ({sample} points, scaled; grid only)",
        base,
        "`auvform sweep --delay 1:4`",
        ours,
        "< 2.5 s wall",
        ours.wall < 2.5,
        f"best {best.get('verdict')} at rank {best.get('rank')}",
    )


def row_grid_kernel(repeat: int, sample: int) -> Line:
    from bench_sweep import FILE, GRID, _ours_sweep, naive_per_point

    from auvform.config import load
    from auvform.sweep import Grid, parse_range
    from auvform.topology import eigenvalues

    fleet = load(FILE)
    grid = Grid(*(parse_range(x, n) for x, n in zip(GRID, ("alpha", "beta", "T"))))
    M, lam = fleet.topologies[0].M, eigenvalues(fleet.topologies[0])
    t, per_point = in_process(lambda: naive_per_point(grid, M, lam, sample=sample))
    base = Timed(per_point * grid.points, t.cpu / sample * grid.points, t.load, "", "", 0)
    load = load_now()
    c0 = time.process_time()
    res = _ours_sweep(fleet, grid, repeat=max(repeat, 5), keep_arrays=False)
    cpu = (time.process_time() - c0) / max(repeat, 5)
    ours = Timed(res.seconds, cpu, load, "", "", 0)
    ratio = base.wall / ours.wall
    return Line(
        "d",
        f"no-delay grid kernel, {grid.points:,} points (counts and best points, in process)",
        f"`eigvals(P)` of (10) per point ({sample} points, scaled)",
        base,
        "`sweep(keep_arrays=False)`, best of 5 (CPU: the mean of the 5)",
        ours,
        "≥ 6,000× the baseline",
        ratio >= 6000,
        f"feasible {res.feasible:,}, disagreements with Theorem 1 {res.disagreements}",
    )


@contextmanager
def local_cluster(address: str | None) -> Iterator[str]:
    if address is not None:
        yield address
        return
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


def _ex3_variants(folder: Path, count: int = 12) -> int:
    """``count`` copies of Example 3 with α = 0.060, 0.061, … (each a new fleet: solved, never
    reused), named apart; returns ``count``."""
    folder.mkdir()
    text = EX3.read_text(encoding="utf-8")
    for i in range(count):
        alpha = f"{0.060 + 0.001 * i:.3f}"
        new = text.replace("alpha: 0.068", f"alpha: {alpha}").replace(
            "name: paper-example-3", f"name: example-3-alpha-{alpha}"
        )
        assert new.count(f"alpha: {alpha}") == 1 and f"example-3-alpha-{alpha}" in new
        (folder / f"example-3-{i:02d}.yaml").write_text(new, encoding="utf-8")
    return count


def rows_distributed(tmp: Path, repeat: int, scheduler: str | None) -> Iterator[Line]:
    gate_dir = tmp / "gate"
    gate_dir.mkdir()
    files = sorted((ROOT / "configs").glob("*.yaml")) + sorted((ROOT / "examples").glob("*.yaml"))
    for p in files:
        shutil.copyfile(p, gate_dir / p.name)
    gate = ["certify", *(str(gate_dir / p.name) for p in files), "-f", "json"]
    variants = _ex3_variants(tmp / "variants")
    balanced = ["certify", str(tmp / "variants"), "-f", "json"]
    cases: list[tuple[str, list[str], bool]] = [
        (
            f"gate over the {len(files)} shipped fleet files (`certify`, with simulation; "
            "remus-leader-frame.yaml alone is most of the work)",
            gate,
            True,
        ),
        (
            f"gate over {variants} variants of Example 3 (α = 0.060 … 0.071, each solved; "
            "files of similar cost)",
            balanced,
            True,
        ),
        (
            "sweep certifying its candidates one by one (constant delay 1..3)",
            SWEEP_CERTIFYING,
            False,
        ),
        ("16 REMUS 100 runs (`simulate --plant remus100 --runs 16`)", REMUS, False),
    ]
    where = "a 2-worker LocalCluster" if scheduler is None else scheduler
    # the one-process and --jobs runs before the cluster starts (its idle workers cost a little)
    local: dict[str, tuple[Timed, Timed | None]] = {}
    for name, args, has_jobs in cases:
        one = auvform(args, repeat)
        _check(one.returncode in (0, 1), f"(e) {name}: exited {one.returncode}", one)
        local[name] = (one, auvform([*args, "--jobs", "2"], repeat) if has_jobs else None)

    def line(name: str, one: Timed, label: str, t: Timed) -> Line:
        _check(t.returncode == one.returncode, f"(e) {name} {label}: exit differs", t)
        diff = first_difference(_untimed(json.loads(one.stdout)), _untimed(json.loads(t.stdout)))
        _check(diff is None, f"(e) {name} {label}: JSON differs from one process at {diff}")
        return Line(
            "e",
            name,
            "one process",
            one,
            label,
            t,
            "≤ 0.6× one process (wall)",
            t.wall <= 0.6 * one.wall,
            f"JSON identical to one process; {label} / one process = "
            f"{t.wall / one.wall:.2f} (wall); "
            + (
                "CPU of the client only (the workers are the cluster's)"
                if "scheduler" in label
                else "CPU includes the worker processes"
            ),
        )

    for name, _args, _ in cases:
        one, jobs = local[name]
        if jobs is not None:
            yield line(name, one, "`--jobs 2`", jobs)
    with local_cluster(scheduler) as address:
        for name, args, _ in cases:
            one = local[name][0]
            yield line(
                name,
                one,
                f"`--scheduler` ({where})",
                auvform([*args, "--scheduler", address], repeat),
            )


QUICK = {"a", "b", "d"}


def lines(quick: bool, repeat: int, only: set[str], scheduler: str | None) -> Iterator[Line]:
    """The rows, each as soon as it is measured (a failure later leaves the earlier ones)."""
    wanted = (only or ({"a", "b", "c", "d", "e"} if not quick else QUICK)).copy()
    with tempfile.TemporaryDirectory(prefix="auvform-headline-") as d:
        tmp = Path(d)
        if "a" in wanted:
            yield row_certify(tmp, repeat)
        if "b" in wanted:
            yield row_simulate(repeat, 4 if quick else 20)
        if "c" in wanted:
            yield row_sweep_delay(repeat, 20 if quick else 100)
        if "d" in wanted:
            yield row_grid_kernel(repeat, 500 if quick else 3000)
        if "e" in wanted:
            yield from rows_distributed(tmp, 1 if quick else max(1, repeat - 1), scheduler)


def _register_bench_sweep() -> None:
    """bench/sweep.py is imported as ``bench_sweep`` (``sweep`` would shadow nothing but read
    as auvform's)."""
    import importlib.util

    if "bench_sweep" in sys.modules:
        return
    spec = importlib.util.spec_from_file_location("bench_sweep", ROOT / "bench" / "sweep.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_sweep"] = mod
    spec.loader.exec_module(mod)


def compile_bytecode() -> str:
    """Byte-compile auvform/ (what ``pip install`` of a wheel does) and say so.

    With ``PYTHONDONTWRITEBYTECODE`` set (as in some sandboxes and CI images) Python never
    writes ``__pycache__``, and every ``auvform`` process then compiles all its modules from
    source: about 0.3 s of CPU per process here, which no installed copy pays. The .pyc files
    are read even with that variable set, so writing them once measures the installed state.
    """
    import compileall

    ok = compileall.compile_dir(str(ROOT / "auvform"), quiet=1)
    env = "set" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "not set"
    return (
        f"bytecode: auvform/ byte-compiled first ({'ok' if ok else 'FAILED'}; "
        f"PYTHONDONTWRITEBYTECODE is {env})"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="(a), (b), (d) once, small samples")
    ap.add_argument("--repeat", type=int, default=3, help="best of N per process (default 3)")
    ap.add_argument("--only", default="", help="comma-separated subset of a,b,c,d,e")
    ap.add_argument("--scheduler", default=None, help="time (e) on this cluster instead")
    ap.add_argument(
        "--no-compile",
        action="store_true",
        help="do not byte-compile auvform/ first (existing bytecode is still read)",
    )
    ap.add_argument(
        "--doc",
        default=None,
        help="also write this output into the markdown FILE's section "
        "'## bench/headline.py' (replaced if present, else appended)",
    )
    args = ap.parse_args(argv)
    only = {x.strip() for x in args.only.split(",") if x.strip()}
    if only - {"a", "b", "c", "d", "e"} or args.repeat < 1:
        ap.error("--only takes letters a–e; --repeat at least 1")
    _register_bench_sweep()
    import platform

    out: list[str] = []

    def say(text: str) -> None:
        out.append(text)
        print(text, flush=True)

    say(
        f"auvform headline benchmarks: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, best of {1 if args.quick else args.repeat}; "
        f"load average at start {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )
    if not args.no_compile:
        say(compile_bytecode())
    t0 = time.perf_counter()
    got: list[Line] = []
    try:
        for x in lines(args.quick, 1 if args.quick else args.repeat, only, args.scheduler):
            got.append(x)
            say(x.text())
    except Failure as e:
        say(f"FAILED: {e}")
        return 1
    missed = [f"({x.key}) {x.ours_name} [{x.benchmark.split(' (')[0]}]" for x in got if not x.met]
    say(
        f"{len(got) - len(missed)} of {len(got)} goals met"
        + (f"; missed: {', '.join(missed)}" if missed else "")
        + f"; {time.perf_counter() - t0:.0f} s in all; load average at end "
        + " ".join(f"{x:.2f}" for x in os.getloadavg())
    )
    if any(x.key == "e" for x in got):
        say(
            "on a real cluster: `dask scheduler` on one machine (it prints tcp://HOST:8786), "
            "`dask worker tcp://HOST:8786` on each worker machine (the same auvform with its "
            "'cluster' extra), then `auvform certify|sweep|simulate ... --scheduler "
            "tcp://HOST:8786`; time it with `python bench/headline.py --only e --scheduler "
            "tcp://HOST:8786`"
        )
    if args.doc is not None:
        write_section(
            Path(args.doc), " ".join(["python bench/headline.py", *(argv or sys.argv[1:])]), out
        )
    return 0


SECTION = "## bench/headline.py"


def write_section(doc: Path, command: str, out: list[str]) -> None:
    """Replace (or append) this script's section of a markdown file with ``out``."""
    text = doc.read_text(encoding="utf-8") if doc.exists() else ""
    body = (
        f"{SECTION} (issue 27: the headline commands)\n\n"
        f"Written by `{command}`; its output verbatim (wall and CPU seconds, the load average\n"
        "sampled before each measurement; see the script's docstring for what each row runs).\n"
        "The goals are for a quiet machine: with a load above the number of cores, wall times\n"
        "grow by about load / cores (and parallel runs gain nothing); compare the CPU column.\n\n"
        "```\n" + "\n".join(out) + "\n```\n"
    )
    start = text.find(SECTION)
    if start < 0:
        text = text.rstrip("\n") + "\n\n" + body
    else:
        end = text.find("\n## ", start + len(SECTION))
        text = text[:start] + body + ("" if end < 0 else text[end + 1 :])
    doc.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    raise SystemExit(main())
