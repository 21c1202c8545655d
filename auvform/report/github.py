"""GitHub Actions workflow commands: one ``::error`` line per file that is not certified.

Text from files (names, keys, messages) is first made one printable line by
`auvform.report.escape.escape` (so nothing can start a line of its own, and in particular no
``::`` workflow command), then encoded as GitHub requires: ``%``, CR and LF in messages, and
also ``:`` and ``,`` in property values.
"""

from __future__ import annotations

from collections.abc import Sequence

from auvform.certification import CertifyResult
from auvform.report.escape import escape

__all__ = ["escape_data", "escape_property", "render_github"]


def escape_data(s: str) -> str:
    """Escape a message: `escape`, then %, CR and LF as GitHub requires."""
    return escape(s).replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(s: str) -> str:
    """Escape a property value (also ':' and ',')."""
    return escape_data(s).replace(":", "%3A").replace(",", "%2C")


def render_github(results: Sequence[CertifyResult]) -> str:
    lines = []
    for r in results:
        if r.verdict == "certified":
            continue
        props = [f"file={escape_property(r.file)}"]
        if r.line is not None:
            props.append(f"line={int(r.line)}")
            column = getattr(r, "column", None)
            if column is not None:
                props.append(f"col={int(column)}")
        props.append("title=auvform")
        msg = f"{r.verdict}: {r.message}"
        if r.verdict != "invalid" and r.key:
            msg = f"{r.verdict}: {r.key}: {r.message}"
        lines.append(f"::error {','.join(props)}::{escape_data(msg)}")
    return "\n".join(lines)
