"""Certificates at the points of a gain search, reused across neighbouring points.

`auvform.sweep` (the best certified point of a grid) and `auvform.margins` (how far the gains
may move) decide many nearby points of one fleet. At each point the modes that `certify`
analyses as one switched system (`switched_modes`: the reduced lifts of (17), or P of (10))
are split into the diagonal blocks of their strongly connected cascade (`block_modes`), and a
point is certified by one verified quadratic certificate per block (`certify_blocks`),
cheapest first: the certificates already found at other points, re-verified on this point's
own matrices by `auvform.switching.verify_quadratic_certificate` (independently of the solver
that found them), and only then one SDP per block. A certificate is a proof for the matrices it
is verified on, wherever it was found, so reusing one is as sound as solving anew.

Soundness of the split: `block_modes`' docstring (a block lower triangular family has the joint
spectral radius of its worst diagonal-block family).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from auvform.config import FleetConfig

if TYPE_CHECKING:
    from collections.abc import Callable

    from auvform.switching import QuadraticCertificate

_OUT = object()  # a solve budget ran out (`certify_blocks`)

__all__ = [
    "DECIDE_TARGET",
    "TOL",
    "Point",
    "block_modes",
    "certify_blocks",
    "is_switched",
    "product_witness",
    "switched_modes",
    "tighten",
]

TOL = 1e-9  # certified only when the verified bound is below 1 − TOL (as `certify`)
DECIDE_TARGET = 1.0 - 1e-5  # the permissive SDP question: any quadratic function below 1?


@dataclass
class Point:
    """One candidate's block-triangular mode set (see `block_modes`)."""

    full: list[np.ndarray]  # the analysis modes certify uses (reduced lifts, or P of (10))
    blocks: list[list[np.ndarray]]  # diagonal blocks of the permuted modes, one list per block
    same_as: list[int]  # block c equals block same_as[c] (identical matrices: solved once)
    rho: list[float]  # max spectral radius per block


def switched_modes(fleet: FleetConfig, a: float, b: float, T: float) -> list[np.ndarray]:
    """The matrices `certify` analyses as one switched system (reduced lifts, or P of (10))."""
    from auvform.spectra import closed_loop_matrix, reduced_delay_matrix

    if fleet.delay is None:
        return [closed_loop_matrix(t.M, a, b, T) for t in fleet.topologies]
    dm = fleet.delay.max
    return [
        reduced_delay_matrix(t, a, b, T, d, dm)
        for t in fleet.topologies
        for d in fleet.delay.values
    ]


def block_modes(fleet: FleetConfig, mats: list[np.ndarray]) -> Point:
    """Split a single topology's delay modes into the diagonal blocks of its SCC cascade.

    With one topology, every reduced mode is block lower triangular after the permutation of
    `auvform.delayblocks.permutation` (proof in that module's doc). The zero pattern is checked
    exactly on these very matrices; if it does not hold (or there are several topologies, or no
    delay) the whole mode set is one block.

    Soundness: for a block lower triangular family the joint spectral radius is the largest one
    of its diagonal-block families (Jungers 2009, Prop. 1.5: a product's block (i, j) is a sum of
    at most k^(c−1) products of diagonal and off-diagonal blocks, so ‖Π_k‖ ≤ C k^(c−1) γ^k with
    γ the largest block bound). A verified quadratic certificate with γ_c < 1 for every block's
    family therefore proves JSR ≤ max γ_c < 1: stability under every delay sequence.
    """
    rho_of = [float(np.abs(np.linalg.eigvals(A)).max()) for A in mats]
    whole = Point(mats, [mats], [0], [max(rho_of)])
    if fleet.delay is None or len(fleet.topologies) != 1:
        return whole
    from auvform.delayblocks import permutation

    perm, slices = permutation(fleet.topologies[0], fleet.delay.max)
    if len(slices) == 1:
        return whole
    permuted = [A[np.ix_(perm, perm)] for A in mats]
    for R in permuted:
        for i, si in enumerate(slices):
            for sj in slices[i + 1 :]:
                if np.any(R[si, sj] != 0.0):
                    return whole  # pragma: no cover - excluded by the delayblocks proof
    blocks = [[R[s, s] for R in permuted] for s in slices]
    same_as: list[int] = []
    for c, blk in enumerate(blocks):
        twin = next(
            (
                j
                for j in range(c)
                if same_as[j] == j
                and blocks[j][0].shape == blk[0].shape
                and all(np.array_equal(x, y) for x, y in zip(blocks[j], blk))
            ),
            c,
        )
        same_as.append(twin)
    rho = [max(float(np.abs(np.linalg.eigvals(A)).max()) for A in blk) for blk in blocks]
    return Point(mats, blocks, same_as, rho)


def product_witness(
    mats: list[np.ndarray], max_products: int = 100
) -> tuple[float, tuple[int, ...]]:
    """max ρ(Π)^(1/k) over every product of length k while the count stays ≤ ``max_products``.

    A lower bound on the joint spectral radius; the sequence is in time order.
    """
    m = len(mats)
    best = -1.0
    seq: tuple[int, ...] = (0,)
    level: list[tuple[tuple[int, ...], np.ndarray]] = [((i,), A) for i, A in enumerate(mats)]
    total = 0
    k = 1
    while level and total + len(level) <= max_products:
        total += len(level)
        rho = np.abs(np.linalg.eigvals(np.array([P for _, P in level]))).max(axis=-1) ** (1 / k)
        i = int(np.argmax(rho))
        if rho[i] > best:
            best, seq = float(rho[i]), level[i][0]
        level = [((*s, j), mats[j] @ P) for s, P in level for j in range(m)]
        k += 1
    return best, seq


def certify_blocks(
    pt: Point,
    cache: list[list[np.ndarray]],
    work: list[int],
    max_solves: int,
    decide: bool = True,
    margin: str = "no",
) -> tuple[list[QuadraticCertificate] | None, bool]:
    """Verified certificates for every block of ``pt`` (or None), and whether a solve ran out.

    Cheapest sufficient certificate first: each block tries the certificates already found for
    the same block position at other candidates (``cache``, newest first) with
    `verify_quadratic_certificate` on this block's own matrices, and only then one SDP solve
    (`auvform.quadsdp`), hardest block first; the first block that fails ends the attempt.
    ``margin`` ("last", or "first": before the target SDPs) also asks the margin SDP
    (`auvform.quadsdp.margin_certificate`, re-centred once), whose answer lies deep enough
    inside the feasible set to verify where a target SDP stops on its boundary (and to verify
    at neighbouring points, when it is reused).
    ``work[0]`` counts the solves.
    """
    from auvform.quadsdp import margin_certificate, quadratic_certificate
    from auvform.switching import verify_quadratic_certificate

    certs: list[QuadraticCertificate | None] = [None] * len(pt.blocks)
    order = sorted(range(len(pt.blocks)), key=lambda c: -pt.rho[c])
    for c in order:
        if pt.same_as[c] != c:
            continue
        blk = pt.blocks[c]
        found = None
        for P in reversed(cache[c]):
            v = verify_quadratic_certificate(P, blk, method="reused")
            if v is not None and v.gamma < 1.0 - TOL:
                found = v
                break
        if found is None:
            if work[0] >= max_solves:
                return None, True
            lo = pt.rho[c]
            targets = [DECIDE_TARGET] if decide and c == order[0] else []
            if not targets:
                targets = [lo + 0.5 * (1.0 - lo), DECIDE_TARGET]

            def by_targets(blk: list[np.ndarray] = blk, targets: list[float] = targets) -> Any:
                for g in targets:
                    if work[0] >= max_solves:
                        return _OUT
                    work[0] += 1
                    v = quadratic_certificate(blk, [g])
                    if v is not None and v.gamma < 1.0 - TOL:
                        return v
                return None

            def by_margin(blk: list[np.ndarray] = blk) -> Any:
                start = None
                for _ in range(2):  # the margin SDP, re-centred once
                    if work[0] >= max_solves:
                        return _OUT
                    work[0] += 1
                    v = margin_certificate(blk, start=start)
                    if v is None:
                        return None
                    if v.gamma < 1.0 - TOL:
                        return v
                    start = v.P
                return None

            ways: dict[str, list[Callable[[], Any]]] = {
                "no": [by_targets],
                "last": [by_targets, by_margin],
                "first": [by_margin, by_targets],
            }
            for way in ways[margin]:
                found = way()
                if found is _OUT:
                    return None, True
                if found is not None:
                    break
            if found is None:
                return None, False
            cache[c].append(found.P)
        certs[c] = found
    done: list[QuadraticCertificate] = []
    for c in range(len(pt.blocks)):
        if certs[c] is None:
            certs[c] = certs[pt.same_as[c]]
        cert = certs[c]
        assert cert is not None  # solved above, or the twin (same_as) of a solved block
        done.append(cert)
    return done, False


def tighten(
    pt: Point,
    certs: list[QuadraticCertificate],
    work: list[int],
    max_solves: int,
    steps: int = 4,
) -> list[QuadraticCertificate]:
    """Bisect the γ of the block(s) that set the rate, between ρ and the verified bound.

    Only for the reported best point: a tighter proven rate gives an honest settling time. A
    block already below the others' bound cannot lower the rate and is left alone.
    """
    from auvform.quadsdp import quadratic_certificate

    out = list(certs)
    for c in sorted(range(len(pt.blocks)), key=lambda c: -out[c].gamma):
        if pt.same_as[c] != c:
            continue
        others = max(
            (out[j].gamma for j in range(len(pt.blocks)) if pt.same_as[j] != c), default=0.0
        )
        if out[c].gamma <= others:
            continue
        lo, hi = pt.rho[c], out[c].gamma
        for _ in range(steps):
            if work[0] >= max_solves or hi - lo < 1e-4:
                break
            mid = 0.5 * (lo + hi)
            work[0] += 1
            v = quadratic_certificate(pt.blocks[c], [mid])
            if v is not None and v.gamma < out[c].gamma:
                out[c] = v
                hi = min(mid, v.gamma)
            else:
                lo = mid
    for c in range(len(pt.blocks)):
        if pt.same_as[c] != c:
            out[c] = out[pt.same_as[c]]
    return out


def is_switched(fleet: FleetConfig) -> bool:
    """One switched system over every mode (varying delay, or topology switching without a
    dwell time): the modes `certify` hands to `analyze_switching` as a single group. Not under
    the age model of a delay (``delay.max_increase``): its witnesses are closed walks of the
    transition graph and its certificates may be per delay node, so each candidate goes
    through `certify` itself (`auvform.certification.age`)."""
    d = fleet.delay
    if d is not None:
        if d.age is not None:
            return False
        return d.varying and (len(d.values) > 1 or len(fleet.topologies) > 1)
    return len(fleet.topologies) > 1 and not (fleet.switching and fleet.switching.dwell)
