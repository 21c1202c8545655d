"""One BLAS thread while working on many small matrices (threadpoolctl when installed).

OpenBLAS threads its triangular solves and products even for 12 × 12 matrices; on a machine
whose cores are busy each such call can wait milliseconds for its second thread (measured: a
12 × 12 `solve_triangular` took 9 ms instead of 34 µs under load). Certification and the delay
sweep make thousands of such calls, so they run them with BLAS limited to one thread. Results
do not depend on it (and one thread makes the floating-point summation order fixed).
"""

from __future__ import annotations

from contextlib import AbstractContextManager, nullcontext
from typing import Any

__all__ = ["single_blas"]


def single_blas() -> AbstractContextManager[Any]:
    """A context limiting BLAS to one thread, or a no-op without threadpoolctl."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        return nullcontext()
    limits: AbstractContextManager[Any] = threadpool_limits(1, user_api="blas")
    return limits
