"""JSON rendering of certify results (stdout only, nothing else mixed in)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # annotations only: `jsonable` must not import the certification stack
    from auvform.certification import CertifyResult
    from auvform.config import Delay

VERDICTS = ("certified", "rejected", "inconclusive", "invalid")

__all__ = [
    "delay_to_dict",
    "jsonable",
    "problems_to_list",
    "result_to_dict",
    "results_to_json",
    "summary_counts",
    "tidy_decimal",
]


def jsonable(x: Any) -> Any:
    """Plain JSON values: numpy scalars to Python, non-finite floats to null."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        f = float(x)
        return f if math.isfinite(f) else None
    if isinstance(x, complex):
        return [x.real, x.imag]
    return x


def delay_to_dict(delay: Delay, T: float | None) -> dict[str, Any]:
    """A delay bound given in seconds: the samples it became at T, and the rounding used
    (`auvform.config.Delay.from_seconds`)."""
    out: dict[str, Any] = {"min": delay.min, "max": delay.max, "varying": delay.varying}
    if delay.max_increase is not None:
        out.update(max_increase=delay.max_increase, model=delay.model)
    if delay.seconds is not None:
        out.update(
            min_s=float(delay.seconds[0]),
            max_s=float(delay.seconds[1]),
            T=T,
            rounding="min = floor(min_s / T), max = ceil(max_s / T), in exact decimals",
            text=delay.describe(T),
        )
    return out


def result_to_dict(r: CertifyResult) -> dict[str, Any]:
    from auvform.report.evidence import witness_to_dict  # the certification stack, on use

    out: dict[str, Any] = {
        "file": r.file,
        "name": r.name,
        "verdict": r.verdict,
        "message": r.message,
        "line": r.line,
        "column": r.column,
        "key": r.key,
        "checks": [
            {
                "name": c.name,
                "holds": c.holds,
                "paper": c.paper,
                "summary": c.summary,
                "method": c.method,
                **c.data,
            }
            for c in r.checks
        ],
        "witness": witness_to_dict(r.witness),
        "method": r.method,
        "notes": list(r.notes),
        "delay_model": r.delay_model,
    }
    if r.verdict == "invalid":  # every problem of the file, each at its own position
        out["errors"] = problems_to_list(r.errors)
        out["errors_truncated"] = r.errors_truncated
    if r.rate is not None:
        out["convergence"] = {
            "rate": r.rate,
            "kappa": r.kappa,
            "samples_to_2_percent_bound": r.transient_samples,
            "samples_to_2_percent": r.settling_samples,
            "seconds_to_2_percent": r.settling_seconds,
        }
    doc: dict[str, Any] = jsonable(out)
    return doc


def problems_to_list(problems: Sequence[Any]) -> list[dict[str, Any]]:
    """The problems of an invalid file (`auvform.certification.InputProblem`, or
    `auvform.config.ConfigError`) as JSON objects: file, line, column, key, message."""
    return [
        {
            "file": p.file,
            "line": p.line,
            "column": p.column,
            "key": p.key or None,
            "message": p.message,
        }
        for p in problems
    ]


def summary_counts(results: Sequence[CertifyResult]) -> dict[str, int]:
    return {v: sum(r.verdict == v for r in results) for v in VERDICTS}


def results_to_json(results: Sequence[CertifyResult], warnings: Sequence[str] | None = None) -> str:
    """The `certify` document: every result, the counts and the warnings (ignored input)."""
    doc: dict[str, Any] = {
        "results": [result_to_dict(r) for r in results],
        "summary": summary_counts(results),
        "warnings": list(warnings or []),
    }
    return json.dumps(doc, indent=2, allow_nan=False)


def tidy_decimal(x: float) -> float:
    """The shortest float that prints as the intended decimal of a gain: ``0.30000000000000004``
    (from a linspace) becomes ``0.3``; 12 significant digits are kept, far below any gain's
    meaningful precision, and the result is what ``repr`` prints and JSON carries."""
    return float(f"{x:.12g}")
