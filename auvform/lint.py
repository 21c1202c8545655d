"""Input that is accepted but has no effect: warnings, never errors (stderr, JSON "warnings").

Each warning names its source the way errors do: ``file:line:column: key: ...`` for the fleet
file, the flag for a command-line option. A warning is a `Notice`: the text printed (and in the
JSON ``"warnings"``), which also knows its file, line and column for CI annotations.
"""

from __future__ import annotations

from typing import Any

__all__ = ["Notice", "fleet_warnings", "simulate_option_warnings"]


class Notice(str):
    """A warning: its text (``file:line:column: message``, a `str` wherever text is wanted) and
    where it points (``file``, ``line``, ``column``; None when unknown) with the ``message``
    alone, for a ``::warning file=…,line=…,col=…::message`` annotation."""

    file: str | None
    line: int | None
    column: int | None
    message: str

    def __new__(
        cls,
        message: str,
        file: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> Notice:
        where = "" if file is None else str(file)
        if where and line is not None:
            where += f":{line}" + (f":{column}" if column is not None else "")
        self = super().__new__(cls, f"{where}: {message}" if where else message)
        self.file, self.line, self.column, self.message = file, line, column, message
        return self

    @property
    def text(self) -> str:
        """The message without the position (the annotation carries the position)."""
        return self.message


def _at(fleet: Any, message: str, *keys: str) -> Notice:
    for k in keys:
        line = fleet.line_of(k)
        if line is not None:
            return Notice(message, str(fleet.path), line, fleet.columns.get(k))
    return Notice(message, str(fleet.path))


def fleet_warnings(fleet: Any) -> list[str]:
    """Keys of a loaded fleet file that are ignored (each a `Notice`)."""
    out: list[str] = []
    sw = fleet.switching
    if sw is not None and sw.dwell is not None and len(fleet.topologies) == 1:
        out.append(
            _at(
                fleet,
                "switching.dwell: ignored: the file has a single topology, so nothing switches",
                "switching.dwell",
                "switching",
            )
        )
    d = fleet.delay
    if d is not None and d.max_increase is not None and d.age is None:
        why = (
            "the delay is constant (varying: false)"
            if not d.varying
            else f"it is at least max − min = {d.max - d.min}, so every jump is allowed "
            "(the arbitrary model)"
        )
        out.append(_at(fleet, f"delay.max_increase: ignored: {why}", "delay.max_increase", "delay"))
    return out


def simulate_option_warnings(
    fleet: Any,
    delay_schedule: str | None,
    topology_schedule: str | None,
    delays: str | tuple[int, ...] | None = None,
) -> list[str]:
    """`simulate` options that the file makes meaningless, or that leave its delay range
    (``delays``: the parsed ``--delay-schedule``)."""
    out: list[str] = []
    d = fleet.delay
    if d is not None and delays is not None:
        vals: tuple[int, ...] = ()
        if isinstance(delays, tuple):
            vals = delays
        elif delays.startswith("constant:"):
            vals = (int(delays.split(":", 1)[1]),)
        outside = sorted({v for v in vals if not d.min <= v <= d.max})
        if outside:
            out.append(
                f"--delay-schedule {delay_schedule}: delays {', '.join(map(str, outside))} lie "
                f"outside the file's delay range [{d.min}, {d.max}]: no certificate covers them"
            )
        m = d.age
        jump = next(
            (i for i in range(len(vals)) if len(vals) > 1 and vals[i] > vals[i - 1] + (m or 0)),
            None,
        )
        if m is not None and jump is not None:
            out.append(
                f"--delay-schedule {delay_schedule}: the delay rises from {vals[jump - 1]} to "
                f"{vals[jump]} (repeated cyclically), more than the file's max_increase {m}: "
                "the age model's certificate does not cover it"
            )
    if delay_schedule is not None and fleet.delay is None:
        out.append(
            f"--delay-schedule {delay_schedule}: ignored: {fleet.path} has no delay section "
            "(controller (9) without delay is simulated)"
        )
    if topology_schedule is not None and len(fleet.topologies) == 1:
        out.append(
            f"--topology-schedule {topology_schedule}: ignored: {fleet.path} has a single topology"
        )
    return out
