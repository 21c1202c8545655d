"""The double integrator (6), ẍ = u per channel: the plant the paper's analysis is about.

Two forms: the paper's Euler discretization (7) is `auvform.simulate` (vectorized over runs);
`DoubleIntegrator` here is the continuous-time (6) for `auvform.plants.closed_loop`, integrated
exactly under a zero-order-held input. It is the reference the nonlinear plant converges to as
its integration step shrinks, because feedback linearization makes that plant exactly (6).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["DoubleIntegrator"]


class DoubleIntegrator:
    """State (n, 10): positions then velocities, in the paper's channels [x, y, z, θ, ψ]."""

    name = "double-integrator"
    inputs: tuple[str, ...] = ()

    def initial(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.hstack([x, v])

    def measure(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return state[:, :5], state[:, 5:]

    def derivative(
        self, state: np.ndarray, u: np.ndarray, log: dict[str, Any] | None = None
    ) -> np.ndarray:
        return np.hstack([state[:, 5:], u])
