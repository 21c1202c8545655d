"""Work beyond one process: local worker processes (``--jobs N``) or a Dask distributed cluster
(``--scheduler ADDRESS``), with results in input order.

`ordered_map` applies ``fn(shared, item)`` to every item and yields the results in the order of
the items, each as soon as it and every item before it are done (so a gate streams its verdicts
in input order). ``shared`` (the fleet, its spec, its modes) is sent once per worker: to local
processes by their initializer, to a cluster by ``Client.scatter(..., broadcast=True)``; every
task then carries only its item (a file, a candidate point, a chunk of run indices). Each
task's result depends only on ``shared`` and its item (every budget in auvform counts work,
never seconds, and the workers run BLAS on one thread), so the results are the same whichever
worker ran what, and when: identical to ``jobs=1``.

Why a one-worker cluster was 6.5× slower than one process for 16 REMUS 100 runs (issue 27): the
runs are cut into eight chunks whatever the cluster (`auvform.plants.bridge.run_guided`), and a
batch of runs costs about what one run costs (the per-step Python work is shared by the batch:
10 runs in 6.3 s, one in 5.4 s, bench/remus.py), so eight chunks on one worker cost about
eight batches; the tests' ``processes=False`` cluster adds the GIL, and each task carried the
fleet, the spec and the function again. For the same reason two workers cannot bring a batch
of 16 runs much below the time of a batch of 8 (docs/benchmarks.md). Here the function and its
arguments are sent once per worker (`map_chunks`).

``distributed`` is an optional dependency (extra ``cluster``), imported only when a scheduler
is given. A bad or unreachable address is a `ClusterError`: one line naming ``--scheduler``.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable, Iterable, Iterator, Sequence
from functools import partial
from typing import Any

__all__ = [
    "ClusterError",
    "Workers",
    "chunk_bounds",
    "connect",
    "cpu_jobs",
    "map_chunks",
    "ordered_map",
    "parse_address",
]

CONNECT_SECONDS = 10.0
"""How long to wait for a scheduler to answer (the connection only, never a task)."""


class ClusterError(ValueError):
    """The cluster cannot be used: a bad ``--scheduler`` address, none listening, or
    ``distributed`` missing. Its message is one line naming the flag."""


def parse_address(address: str) -> tuple[str, int]:
    """``tcp://HOST:PORT`` (or ``HOST:PORT``) as (host, port), or a `ClusterError`.

    >>> parse_address("tcp://127.0.0.1:8786")
    ('127.0.0.1', 8786)
    >>> parse_address("tcp://127.0.0.1:notaport")
    Traceback (most recent call last):
    ...
    auvform.cluster.ClusterError: --scheduler: expected tcp://HOST:PORT, got 'tcp://127.0.0.1:notaport'
    """
    text = address.strip()
    rest = text[len("tcp://") :] if text.startswith("tcp://") else text
    host, sep, port = rest.rpartition(":")
    host = host.strip("[]")
    bad = ClusterError(f"--scheduler: expected tcp://HOST:PORT, got {address!r}")
    if "://" in rest or not sep or not host or not port.isdigit() or not port.isascii():
        raise bad
    value = int(port)
    if not 0 < value < 65536:
        raise bad
    return host, value


def connect(address: str) -> Any:
    """A `distributed.Client` on the scheduler at ``address``, or a `ClusterError`.

    The address is parsed and a plain TCP connection tried first, so a typo or a scheduler that
    is not running is told in one line, without building a client that cannot connect (whose
    finalizer would print a traceback at exit).
    """
    host, port = parse_address(address)
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError(
            "--scheduler needs the 'distributed' package: pip install 'auvform[cluster]'"
        ) from None
    try:
        with socket.create_connection((host, port), timeout=CONNECT_SECONDS):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ClusterError(f"--scheduler {address}: no scheduler answers ({reason})") from None
    try:
        client = Client(address, timeout=CONNECT_SECONDS, set_as_default=False)  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(f"--scheduler {address}: cannot connect ({_text(exc)})") from None
    try:
        versions = client.run(_version)
    except Exception as exc:  # a worker that cannot even run a function
        client.close()  # type: ignore[no-untyped-call]
        raise ClusterError(f"--scheduler {address}: the workers failed ({_text(exc)})") from None
    from auvform._version import __version__

    if not versions:
        client.close()  # type: ignore[no-untyped-call]
        raise ClusterError(f"--scheduler {address}: the cluster has no workers")
    other = sorted({v for v in versions.values() if v != __version__})
    if other:
        client.close()  # type: ignore[no-untyped-call]
        raise ClusterError(
            f"--scheduler {address}: workers run auvform {', '.join(map(str, other))}, "
            f"this is {__version__}"
        )
    return client


def _text(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _version() -> str:
    from auvform._version import __version__

    return __version__


_LOST = (TimeoutError, OSError)
"""What a lost scheduler or worker raises (CommClosedError is an OSError); with
`distributed`'s own KilledWorker and cancelled futures, told as a `ClusterError`."""


def _cluster_failure(exc: BaseException) -> bool:
    import asyncio
    import concurrent.futures

    if isinstance(exc, (*_LOST, asyncio.CancelledError, concurrent.futures.CancelledError)):
        return True
    return type(exc).__name__ in ("KilledWorker", "FutureCancelledError")


def chunk_bounds(total: int, parts: int) -> list[tuple[int, int]]:
    """``total`` consecutive indices in ``parts`` chunks of nearly equal size (none empty).

    >>> chunk_bounds(10, 3)
    [(0, 4), (4, 7), (7, 10)]
    """
    parts = max(1, min(parts, total))
    q, r = divmod(total, parts)
    out, lo = [], 0
    for i in range(parts):
        hi = lo + q + (1 if i < r else 0)
        out.append((lo, hi))
        lo = hi
    return out


def worker_threads(client: Any) -> int:
    """Worker threads of the cluster (at least 1)."""
    return max(1, sum(int(v) for v in client.nthreads().values()))


# --------------------------------------------------------------------------- the tasks

_SHARED: Any = None  # a local worker process's ``shared``, set once by its initializer


def _init_local(shared: Any) -> None:
    global _SHARED
    _SHARED = shared
    _one_blas_thread()


def _one_blas_thread() -> None:
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        return
    threadpool_limits(1, user_api="blas")


def _local_call(fn: Callable[[Any, Any], Any], item: Any) -> Any:
    return fn(_SHARED, item)


def _remote_call(fn: Callable[[Any, Any], Any], item: Any, shared: Any = None) -> Any:
    from auvform._threads import single_blas

    with single_blas():  # several tasks share a worker's cores: no BLAS thread waits on another
        return fn(shared, item)


class Workers:
    """Where tasks run, opened once for several maps: a Dask cluster (``scheduler``), local
    worker processes (``jobs`` > 1), or this process. ``shared`` is sent to every worker once.
    Use as a context manager; `map` yields ``fn(shared, item)`` in the order of the items."""

    def __init__(self, shared: Any = None, *, jobs: int = 1, scheduler: str | None = None) -> None:
        self.shared, self.jobs, self.scheduler = shared, jobs, scheduler
        self.client: Any = None
        self.ref: Any = None
        self.pool: Any = None

    def __enter__(self) -> Workers:
        if self.scheduler is not None:
            self.client = connect(self.scheduler)
            if self.shared is not None:
                try:  # one future for the whole object (a tuple would be scattered item by item)
                    self.ref = self.client.scatter([self.shared], broadcast=True)[0]
                except Exception as exc:
                    self.__exit__()
                    raise ClusterError(f"--scheduler {self.scheduler}: {_text(exc)}") from None
        elif self.jobs > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            methods = multiprocessing.get_all_start_methods()
            ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
            self.pool = ProcessPoolExecutor(
                max_workers=self.jobs,
                mp_context=ctx,
                initializer=_init_local,
                initargs=(self.shared,),
            )
        return self

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None

    @property
    def threads(self) -> int:
        """How many tasks run at once: the cluster's worker threads, or the local jobs."""
        if self.client is not None:
            return worker_threads(self.client)
        return max(1, self.jobs if self.pool is not None else 1)

    def map(self, fn: Callable[[Any, Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        """``fn(shared, item)`` for every item, yielded in the order of ``items``; an exception
        raised by a task is raised here when its result is reached."""
        todo = list(items)
        if self.client is not None:
            futures = self.client.map(partial(_remote_call, fn), todo, shared=self.ref, pure=False)
            try:
                for fut in futures:
                    try:
                        got = fut.result()
                    except Exception as exc:
                        if not _cluster_failure(exc):
                            raise  # the task's own error
                        raise ClusterError(
                            f"--scheduler {self.scheduler}: {type(exc).__name__}: {_text(exc)}"
                        ) from None
                    yield got
            finally:
                for fut in futures:
                    fut.cancel()
            return
        if self.pool is None or len(todo) <= 1:
            for item in todo:
                yield fn(self.shared, item)
            return
        pending = [self.pool.submit(_local_call, fn, item) for item in todo]
        try:
            for f in pending:
                yield f.result()
        finally:
            for f in pending:
                f.cancel()


def ordered_map(
    fn: Callable[[Any, Any], Any],
    items: Iterable[Any] | Callable[[int], Iterable[Any]],
    shared: Any = None,
    *,
    jobs: int = 1,
    scheduler: str | None = None,
) -> Iterator[Any]:
    """``fn(shared, item)`` for every item, yielded in the order of ``items`` (`Workers`).

    ``scheduler``: tasks on that Dask cluster; else ``jobs`` > 1: that many local worker
    processes; else in this process. ``items`` may be a function of the number of tasks that
    run at once (e.g. chunks of runs, one per worker thread). ``fn`` must be a module-level
    function (it is pickled by reference).
    """
    with Workers(shared, jobs=jobs, scheduler=scheduler) as w:
        todo = items(w.threads) if callable(items) else items
        yield from w.map(fn, todo)


def cpu_jobs(text: str) -> int:
    """``--jobs``: a count 1..256, or ``auto`` (the CPUs)."""
    if text == "auto":
        return max(1, os.cpu_count() or 1)
    if not text.isdigit() or not 1 <= int(text) <= 256:
        raise ClusterError(f"--jobs: expected a count 1..256 or 'auto', got {text!r}")
    return int(text)


# --------------------------------------------------------------------------- Monte-Carlo chunks


def _chunk_task(shared: tuple[Callable[..., dict[str, Any]], tuple[Any, ...], Any], b: Any) -> Any:
    fn, args, extra = shared
    return fn(*args, b[0], b[1], extra)


def map_chunks(
    scheduler: str,
    fn: Callable[..., dict[str, Any]],
    args: tuple[Any, ...],
    bounds: Sequence[tuple[int, int]],
    extra: Any,
) -> list[dict[str, Any]]:
    """``fn(*args, lo, hi, extra)`` for every (lo, hi) in ``bounds`` on the cluster at
    ``scheduler`` (e.g. ``tcp://127.0.0.1:8786``); results in the order of ``bounds``. The
    function and its arguments are sent once per worker; each task is its (lo, hi).

    Raises `ClusterError` (a ValueError) with one line when ``distributed`` is missing or the
    scheduler cannot be reached.
    """
    return list(ordered_map(_chunk_task, bounds, (fn, args, extra), scheduler=scheduler))
