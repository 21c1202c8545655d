"""Progress on stderr for the CLI: bars on a terminal, plain lines when asked, else nothing.

The core reports with `auvform.progress.tick`; `ProgressView.phase` listens for the duration of
one phase of a command (one file certified, one simulation, the sweep's certification) and
draws every sub-phase that ticks inside it:

* stderr a terminal (and not ``-q``): a transient rich display, a spinner for the phase and
  a bar with its percentage for each sub-phase that ticks (SDP solves, switching product
  search, the confirming simulation, REMUS runs, the sweep's candidates);
* ``--progress`` with stderr not a terminal (a log, a CI job, a test): plain lines,
  ``auvform: <phase>`` and ``auvform: progress: <sub-phase> 40 %`` at each new tenth of a run
  of a sub-phase, so a log grows by a bounded number of lines per run;
* ``-q``, ``--no-progress``, or stderr not a terminal without ``--progress``: nothing.

Progress never reaches stdout, and the listener only observes (`auvform.progress`), so what a
command prints on stdout and its exit code are the same with or without it.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from typing import Any

from rich.console import Console

from auvform import progress
from auvform.report.escape import escape

__all__ = ["PhaseHandle", "PlainLines", "ProgressView", "label", "progress_enabled"]


def label(phase: str, done: float, total: float | None) -> str | None:
    """A counting phase's text (``"margins: point {done} of at most {total}"`` becomes
    ``margins: point 3 of at most 97``), or None for a phase shown with its percentage."""
    if "{done}" not in phase:
        return None
    try:
        return phase.format(done=f"{done:g}", total="?" if total is None else f"{total:g}")
    except (KeyError, IndexError, ValueError):
        return phase


def progress_enabled(console: Console, quiet: bool, forced: bool | None) -> bool:
    """Whether progress is shown: never with ``quiet``; as ``forced`` (--progress/--no-progress)
    when given; otherwise only when ``console`` (stderr) is a terminal."""
    if quiet:
        return False
    return forced if forced is not None else console.is_terminal


class PlainLines:
    """A listener writing one line per new tenth of each run of a sub-phase.

    A run of a sub-phase starts with its first tick and again whenever ``done`` goes down (the
    core started the loop anew). With ``total`` unknown, only the start of a run is told.
    """

    def __init__(self, say: Callable[[str], None]) -> None:
        self.say = say
        self.last: dict[str, tuple[float, int]] = {}  # phase -> (done, tenth told)
        self.lock = threading.Lock()

    def __call__(self, phase: str, done: float, total: float | None) -> None:
        with self.lock:
            prev = self.last.get(phase)
            told = -1 if prev is None or done < prev[0] else prev[1]
            counted = label(phase, done, total)
            if total is None or not total > 0:
                tenth = 0
                line = f"auvform: progress: {escape(counted or phase)}"
            else:
                tenth = max(0, min(10, int(10 * done / total)))
                shown = counted or f"{phase} {10 * tenth} %"
                line = f"auvform: progress: {escape(shown)}"
            self.last[phase] = (done, max(told, tenth))
            if tenth > told:
                self.say(line)


class PhaseHandle:
    """What `ProgressView.phase` yields: ``add`` reports increments from any thread (callbacks
    of code that runs in worker threads, where `auvform.progress.tick` is silent)."""

    def __init__(self, listener: progress.Listener | None) -> None:
        self.listener = listener
        self.done: dict[str, float] = {}
        self.lock = threading.Lock()

    def add(self, phase: str, increment: float, total: float | None) -> None:
        if self.listener is None:
            return
        with self.lock:
            self.done[phase] = self.done.get(phase, 0.0) + increment
            done = self.done[phase]
        with contextlib.suppress(Exception):
            self.listener(phase, done, total)


class _LiveListener:
    """Ticks onto a rich `Progress`: one row per sub-phase (a handful per command), each
    showing its latest run."""

    def __init__(self, bar: Any) -> None:
        self.bar = bar
        self.tasks: dict[str, Any] = {}
        self.lock = threading.Lock()

    def __call__(self, phase: str, done: float, total: float | None) -> None:
        with self.lock:
            text = "  " + escape(label(phase, done, total) or phase)
            if phase not in self.tasks:
                self.tasks[phase] = self.bar.add_task(text, total=total)
            self.bar.update(self.tasks[phase], completed=done, total=total, description=text)


class ProgressView:
    """Progress of a command's long phases on ``console`` (stderr); see the module docstring."""

    def __init__(self, console: Console, quiet: bool = False, forced: bool | None = None) -> None:
        self.console = console
        self.on = progress_enabled(console, quiet, forced)
        self.live = self.on and console.is_terminal

    def say(self, line: str) -> None:
        self.console.print(line, markup=False, highlight=False, soft_wrap=True)

    @contextlib.contextmanager
    def phase(self, text: str) -> Iterator[PhaseHandle]:
        """Show ``text`` and the sub-phases ticking inside the block (nothing when off)."""
        if not self.on:
            with progress.reporting(None):
                yield PhaseHandle(None)
            return
        if not self.live:
            self.say(f"auvform: {escape(text)}")
            lines = PlainLines(self.say)
            with progress.reporting(lines):
                yield PhaseHandle(lines)
            return
        from rich.progress import (
            BarColumn,
            Progress,
            SpinnerColumn,
            TaskProgressColumn,
            TextColumn,
            TimeElapsedColumn,
        )

        columns = (
            SpinnerColumn(),
            TextColumn("{task.description}", markup=False),
            BarColumn(),
            TaskProgressColumn(),
            TimeElapsedColumn(),
        )
        with Progress(*columns, console=self.console, transient=True) as bar:
            bar.add_task(escape(text), total=None)
            live = _LiveListener(bar)
            with progress.reporting(live):
                yield PhaseHandle(live)
