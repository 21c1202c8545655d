"""Progress of long phases, reported by the numerical core and shown (or not) by the CLI.

The core stays pure: a long loop calls ``tick(phase, done, total)`` and nothing more. A tick is
a no-op unless a listener was installed for the current context with `reporting`; the CLI
installs one that draws on stderr (`auvform.report.progress`). A listener only observes: it
receives numbers and returns nothing the caller reads, so no result can depend on whether
progress is shown (tests/test_progress.py compares the outputs with and without it).

The listener lives in a `contextvars.ContextVar`, so it is scoped to the ``with`` block and to
the thread that installed it: threads started inside the block (a ``ThreadPoolExecutor``) do not
inherit it, and their ticks are silent. Exceptions raised by a listener are swallowed: showing
progress must never change what is computed.

Example
-------
>>> from auvform import progress
>>> seen = []
>>> with progress.reporting(lambda phase, done, total: seen.append((phase, done, total))):
...     for k in range(3):
...         progress.tick("search", k + 1, 3)
>>> seen
[('search', 1, 3), ('search', 2, 3), ('search', 3, 3)]
>>> progress.tick("search", 1, 3)  # nobody listens: nothing happens
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Iterator, Sequence

__all__ = ["Listener", "active", "reporting", "tick", "tick_item"]

Listener = Callable[[str, float, float | None], None]
"""``listener(phase, done, total)``: ``done`` of ``total`` units of ``phase`` (total None: unknown)."""

_LISTENER: contextvars.ContextVar[Listener | None] = contextvars.ContextVar(
    "auvform_progress", default=None
)


def tick(phase: str, done: float, total: float | None = None) -> None:
    """Report that ``done`` of ``total`` units of ``phase`` are finished (no-op without listener).

    ``done`` is cumulative within one run of the phase (a new run starts again from a smaller
    value); units are the phase's own (levels, solves, samples, work units).
    """
    listener = _LISTENER.get()
    if listener is None:
        return
    # the listener only observes; nothing it does may reach the computation
    with contextlib.suppress(Exception):
        listener(phase, done, total)


def tick_item(phase: str, item: object, items: Sequence[object]) -> None:
    """`tick` for a loop over ``items`` now at ``item``: done = its position (from 1), found
    by identity first, then equality; nothing is computed when nobody listens.

    >>> with reporting(lambda p, d, t: print(p, d, t)):
    ...     for x in [0.5, 0.9]:
    ...         tick_item("targets", x, [0.5, 0.9])
    targets 1 2
    targets 2 2
    """
    if _LISTENER.get() is None:
        return
    with contextlib.suppress(Exception):
        seq = list(items)
        done = next(
            (i for i, x in enumerate(seq, 1) if x is item),
            next((i for i, x in enumerate(seq, 1) if x == item), 0),
        )
        tick(phase, done, len(seq))


def active() -> bool:
    """Whether a listener is installed in this context (to skip building costly labels)."""
    return _LISTENER.get() is not None


@contextlib.contextmanager
def reporting(listener: Listener | None) -> Iterator[None]:
    """Send the ticks made inside the block (in this context) to ``listener`` (None: silence)."""
    token = _LISTENER.set(listener)
    try:
        yield
    finally:
        _LISTENER.reset(token)
