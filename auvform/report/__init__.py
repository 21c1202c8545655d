"""Renderers: results → text (rich), JSON, GitHub annotations, JUnit XML.

Renderers only format; they compute nothing. Every format covers every verdict, parse errors
included.
"""

from auvform.report.json import result_to_dict, results_to_json, summary_counts
from auvform.report.text import render_text, render_topology

__all__ = ["render_text", "render_topology", "result_to_dict", "results_to_json", "summary_counts"]
