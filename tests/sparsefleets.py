"""Large fleets for the tests: sparse topologies wrapped in a fleet, and their certify verdict."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from auvform.certification import CertifyOptions, CertifyResult, certify
from auvform.config import FleetConfig, loads
from auvform.large import SparseTopology
from auvform.topology import Topology


def sparse_of(t: Topology) -> SparseTopology:
    i, j = np.nonzero(t.adjacency)
    return SparseTopology.from_arrays(t.name, t.n, np.flatnonzero(t.leader_links), i, j)


def sparse_fleet(
    tops: SparseTopology | list[SparseTopology],
    g: tuple[float, float, float],
    delay: str = "",
    dwell: str = "",
) -> FleetConfig:
    """A fleet holding ``tops`` on the sparse path (whatever their size), gains ``g``, and the
    YAML ``delay`` / ``switching`` sections given."""
    tops = [tops] if isinstance(tops, SparseTopology) else list(tops)
    base = loads(
        "version: 1\nfollowers: 1\ntopologies: [{leader: [1], edges: []}]\n"
        f"gains: {{alpha: {g[0]}, beta: {g[1]}, T: {g[2]}}}\n{delay}{dwell}",
        "large.yaml",
    )
    return replace(base, followers=tops[0].n, topologies=(), sparse=tuple(tops))


def decide(
    top: SparseTopology, alpha: float, beta: float, T: float, delay: str = ""
) -> CertifyResult:
    """The certify verdict of one sparse topology (no simulation)."""
    return certify(sparse_fleet(top, (alpha, beta, T), delay), CertifyOptions(simulate=False))


def check(r: CertifyResult, name: str) -> Any:
    c = r.check(name)
    assert c is not None, [x.name for x in r.checks]
    return c


def ring(n: int, leader_every: int = 1) -> SparseTopology:
    i = np.arange(n)
    rows = np.concatenate([i, i])
    cols = np.concatenate([(i + 1) % n, (i - 1) % n])
    return SparseTopology.from_arrays("ring", n, np.arange(0, n, leader_every), rows, cols)


def random_graph(
    n: int, extra: int, leaders: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A connected random undirected graph (a random spanning tree plus ``extra`` edges)."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n)
    pairs = {tuple(sorted((int(perm[k]), int(perm[rng.integers(0, k)])))) for k in range(1, n)}
    while len(pairs) < n - 1 + extra:
        a, b = sorted(rng.integers(0, n, 2).tolist())
        if a != b:
            pairs.add((a, b))
    p = np.array(sorted(pairs))
    i = np.concatenate([p[:, 0], p[:, 1]])
    j = np.concatenate([p[:, 1], p[:, 0]])
    return i, j, np.sort(rng.choice(n, leaders, replace=False))


def beta_for(star: float, alpha: float = 0.25, T: float = 0.2) -> float:
    """β with λ* = 4 / (T(2β − αT)) close to ``star`` (docs/theory.md §8.1)."""
    return round((4 / (T * star) + alpha * T) / 2, 9)


def write_fleet(
    d: Path, name: str, n: int, i: np.ndarray, j: np.ndarray, leader: np.ndarray, tail: str
) -> Path:
    """A fleet file with ``edges_file`` (0-based arrays written 1-based) and the YAML ``tail``
    (gains, delay, …)."""
    np.savez(d / f"{name}.npz", i=np.asarray(i) + 1, j=np.asarray(j) + 1)
    (d / f"{name}-leader.txt").write_text("".join(f"{int(k) + 1}\n" for k in leader))
    f = d / f"{name}.yaml"
    f.write_text(
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader_file: {name}-leader.txt\n"
        f"    edges_file: {name}.npz\n{tail}"
    )
    return f
