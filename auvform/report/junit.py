"""JUnit XML: one <testcase> per file; <failure> for rejected/inconclusive, <error> for invalid.

Every string from outside (file names, topology names, keys, messages) goes through
`auvform.report.escape.escape` line by line, so the document is well-formed XML 1.0 whatever
the input holds (control characters, bytes that are not UTF-8, lone surrogates).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from auvform.certification import CertifyResult
from auvform.report.escape import escape

__all__ = ["render_junit"]


def _text(s: str) -> str:
    """Escaped text that keeps its line breaks (element text, not attributes)."""
    return "\n".join(escape(line) for line in str(s).split("\n"))


def render_junit(results: Sequence[CertifyResult], seconds: Sequence[float] | None = None) -> str:
    """One ``<testcase>`` per file, with its ``time`` in seconds when ``seconds`` is given."""
    failures = sum(r.verdict in ("rejected", "inconclusive") for r in results)
    errors = sum(r.verdict == "invalid" for r in results)
    suite = ET.Element(
        "testsuite",
        name="auvform certify",
        tests=str(len(results)),
        failures=str(failures),
        errors=str(errors),
    )
    if seconds is not None:
        suite.set("time", f"{sum(seconds):.3f}")
    for i, r in enumerate(results):
        case = ET.SubElement(suite, "testcase", classname="auvform.certify", name=escape(r.file))
        if seconds is not None:
            case.set("time", f"{seconds[i]:.3f}")
        detail = "\n".join(
            f"{c.name}{' (paper)' if c.paper else ''}: {'undecided' if c.holds is None else ('yes' if c.holds else 'no')}: {c.summary}"
            for c in r.checks
        )
        if r.verdict == "invalid":
            lines = [p.text for p in r.errors] or [r.message]
            if r.errors_truncated:
                lines.append(f"stopped after {len(r.errors)} errors")
            more = f" (and {len(r.errors) - 1} more)" if len(r.errors) > 1 else ""
            el = ET.SubElement(case, "error", message=escape(r.message + more), type="invalid")
            el.text = _text("\n".join(lines))
        elif r.verdict != "certified":
            el = ET.SubElement(case, "failure", message=escape(r.message), type=escape(r.verdict))
            el.text = _text(detail)
        else:
            out = ET.SubElement(case, "system-out")
            out.text = _text(r.message + "\n" + detail)
    ET.indent(suite)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suite, encoding="unicode")
