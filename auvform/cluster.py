"""Monte-Carlo chunks on a Dask distributed cluster (``simulate --runs N --scheduler ADDRESS``).

The runs of a simulation are split into chunks of consecutive run indices; each chunk is one
batched computation (`auvform.plants.guidance.guided_chunk`) whose inputs depend only on the
seed and the run indices, so a chunk computed on a worker equals the same chunk computed here.
`distributed` is an optional dependency (extra ``cluster``), imported only when a scheduler is
given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

__all__ = ["map_chunks"]


def _one(
    fn: Callable[..., dict[str, Any]], args: tuple[Any, ...], extra: Any, b: tuple[int, int]
) -> dict[str, Any]:
    return fn(*args, b[0], b[1], extra)


def map_chunks(
    scheduler: str,
    fn: Callable[..., dict[str, Any]],
    args: tuple[Any, ...],
    bounds: Sequence[tuple[int, int]],
    extra: Any,
) -> list[dict[str, Any]]:
    """``fn(*args, lo, hi, extra)`` for every (lo, hi) in ``bounds`` on the cluster at
    ``scheduler`` (e.g. ``tcp://127.0.0.1:8786``); results in the order of ``bounds``.

    Raises ValueError with one line when ``distributed`` is missing or the scheduler cannot be
    reached.
    """
    try:
        from distributed import Client
    except ImportError:
        raise ValueError(
            "--scheduler needs the 'distributed' package: pip install 'auvform[cluster]'"
        ) from None
    try:
        client = Client(scheduler, timeout=10, set_as_default=False)  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        futures = client.map(partial(_one, fn, args, extra), list(bounds), pure=False)
        return list(client.gather(futures))  # type: ignore[no-untyped-call]
    finally:
        client.close()  # type: ignore[no-untyped-call]
