from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from auvform.topology import Topology

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    derandomize=True,  # the suite gives the same answer on every run and runner
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "explore", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

SLOW = os.environ.get("AUVFORM_SLOW_TESTS") == "1"
"""Heavier property runs (AUVFORM_SLOW_TESTS=1); the default is the small CI profile."""

EX1 = Topology.from_edges(
    "ideal", 4, [1, 2, 3, 4], [(i, j) for i in range(1, 5) for j in range(1, 5) if i != j]
)
EX2 = Topology.from_edges("degraded", 4, [1], [(1, 2), (2, 1), (3, 1), (4, 3)])


@pytest.fixture
def write(tmp_path):
    """Write a dedented YAML document to a file and return its path."""

    def _write(text: str, name: str = "fleet.yaml") -> Path:
        p = tmp_path / name
        p.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
        return p

    return _write


@st.composite
def topologies(draw, n_min: int = 1, n_max: int = 6, directed: bool = True, reachable=None):
    """Random follower graphs with random leader links."""
    n = draw(st.integers(n_min, n_max))
    bits = draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))
    A = np.array(bits, dtype=float).reshape(n, n)
    np.fill_diagonal(A, 0.0)
    if not directed:
        A = np.maximum(A, A.T)
    b = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)), dtype=float)
    if reachable is True and not b.any():
        b[draw(st.integers(0, n - 1))] = 1.0
    return Topology("random", b, A)


gains = st.tuples(st.floats(0.01, 3.0), st.floats(0.01, 3.0), st.floats(0.01, 1.0))
