"""Renderers: results → text (rich), JSON, GitHub annotations, JUnit XML.

Renderers only format; they compute nothing. Every format covers every verdict, parse errors
included. The names below are imported on first use, so that ``auvform.report.escape`` (which
the loader needs) does not pull in the certification stack and SciPy.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["render_text", "render_topology", "result_to_dict", "results_to_json", "summary_counts"]

_HOME = {
    "render_text": "auvform.report.text",
    "render_topology": "auvform.report.text",
    "result_to_dict": "auvform.report.json",
    "results_to_json": "auvform.report.json",
    "summary_counts": "auvform.report.json",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    raise AttributeError(f"module 'auvform.report' has no attribute {name!r}")
