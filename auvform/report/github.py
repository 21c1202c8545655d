"""GitHub Actions workflow commands: ``::error`` lines for the files not certified (one per
problem of an invalid file) and ``::warning`` lines for input that is accepted but ignored.

Text from files (names, keys, messages) is first made one printable line by
`auvform.report.escape.escape` (so nothing can start a line of its own, and in particular no
``::`` workflow command), then encoded as GitHub requires: ``%``, CR and LF in messages, and
also ``:`` and ``,`` in property values.
"""

from __future__ import annotations

from collections.abc import Sequence

from auvform.certification import CertifyResult
from auvform.report.escape import escape

__all__ = ["annotation", "escape_data", "escape_property", "render_github", "render_warnings"]


def escape_data(s: str) -> str:
    """Escape a message: `escape`, then %, CR and LF as GitHub requires."""
    return escape(s).replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(s: str) -> str:
    """Escape a property value (also ':' and ',')."""
    return escape_data(s).replace(":", "%3A").replace(",", "%2C")


def annotation(
    kind: str, message: str, file: str | None, line: int | None, column: int | None
) -> str:
    """One workflow command: ``::error file=F,line=L,col=C,title=auvform::message`` (``kind``
    is ``error`` or ``warning``); the position's parts only when known."""
    props = []
    if file is not None:
        props.append(f"file={escape_property(file)}")
        if line is not None:
            props.append(f"line={int(line)}")
            if column is not None:
                props.append(f"col={int(column)}")
    props.append("title=auvform")
    return f"::{kind} {','.join(props)}::{escape_data(message)}"


def render_github(results: Sequence[CertifyResult]) -> str:
    """One ``::error`` per file not certified, on the line (and column) of the key concerned;
    an invalid file gets one per problem found, each at its own position."""
    lines = []
    for r in results:
        if r.verdict == "certified":
            continue
        if r.verdict == "invalid" and r.errors:
            for p in r.errors:
                key = f"{p.key}: " if p.key else ""
                lines.append(
                    annotation("error", f"invalid: {key}{p.message}", p.file, p.line, p.column)
                )
            continue
        msg = f"{r.verdict}: {r.message}"
        if r.verdict != "invalid" and r.key:
            msg = f"{r.verdict}: {r.key}: {r.message}"
        lines.append(annotation("error", msg, r.file, r.line, r.column))
    return "\n".join(lines)


def render_warnings(warnings: Sequence[object]) -> str:
    """One ``::warning`` per warning (`auvform.lint.Notice`: at its file, line and column when
    it has them; any other text as a bare ``::warning``)."""
    return "\n".join(
        annotation(
            "warning",
            getattr(w, "text", str(w)),
            getattr(w, "file", None),
            getattr(w, "line", None),
            getattr(w, "column", None),
        )
        for w in warnings
    )
