"""The consensus controllers of the paper in their plain, per-sample form.

`consensus_input` evaluates controller (9) (d = 0) or (17) (delay d) for all followers at one
sample. It is the readable reference that the nonlinear-plant simulation uses at every sample
period, and that the vectorized double-integrator core (`auvform.simulate.simulate_core`) is
tested against.

Example
-------
>>> import numpy as np
>>> from auvform.control import consensus_input
>>> b, A = np.array([1.0, 0.0]), np.array([[0.0, 0.0], [1.0, 0.0]])
>>> x = np.array([[1.0], [3.0]]); v = np.zeros((2, 1))
>>> consensus_input(b, A, 0.5, 1.0, 0.2, x, v, x, v, np.zeros(1), np.zeros(1), 0).ravel().tolist()
[-0.5, -1.0]
"""

from __future__ import annotations

import numpy as np

__all__ = ["consensus_input"]


def consensus_input(
    leader_links: np.ndarray,
    adjacency: np.ndarray,
    alpha: float,
    beta: float,
    T: float,
    x: np.ndarray,
    v: np.ndarray,
    x_delayed: np.ndarray,
    v_delayed: np.ndarray,
    x0_delayed: np.ndarray,
    v0_delayed: np.ndarray,
    d: int,
) -> np.ndarray:
    """u_i(k) of (17) (of (9) when d = 0) for every follower; arrays are (n, channels).

    ``x`` holds x̃_i = x_i − Δ_i (Remark 1) at time k, ``x_delayed``/``v_delayed`` the followers'
    states at k − d, ``x0_delayed``/``v0_delayed`` the leader's at k − d:

        u_i = α b_i0 (x_0(k−d) − x̃_i(k)) + β b_i0 (v_0(k−d) − v_i(k))
              + α Σ_j a_ij (x̃_j(k−d) − x̃_i(k)) + β Σ_j a_ij (v_j(k−d) − v_i(k))
              + α d T (b_i0 + Σ_j a_ij) v_i(k−d).
    """
    b = np.asarray(leader_links, dtype=float)[:, None]
    A = np.asarray(adjacency, dtype=float)
    deg_a = A.sum(axis=1)[:, None]
    u = alpha * b * (x0_delayed - x) + beta * b * (v0_delayed - v)
    u += alpha * (A @ x_delayed - deg_a * x) + beta * (A @ v_delayed - deg_a * v)
    u += alpha * d * T * (b + deg_a) * v_delayed
    return np.asarray(u, dtype=float)
