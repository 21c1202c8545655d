"""The certificate records the structural deciders state themselves (docs/certificates.md §4).

A large fleet's enclosure of the spectrum of B + L (`auvform.large`), a block-triangular
family decided component by component, and a witness carried by one diagonal block are proven
from data the decider already holds (weight vectors, dyadic shifts, the components' own
certificates); this module writes them as `auvform.certificate.CertificateRecord`s, which
`auvform verify` re-checks from the fleet data alone (`auvform.verifysparse`).

Example
-------
>>> from fractions import Fraction
>>> rec = block_witness_record([("t", None)], None, (3,), (), 1.02)
>>> rec.kind, rec.gammas, rec.payload.followers
('block-witness', (Fraction(51, 50),), (3,))
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from auvform.certbuild import quadratic_record, rate_above_one
from auvform.certificate import CertificateRecord, ModeRef, rate_below_one
from auvform.sparsecert import BlockWitnessProof, BoundProof, ComponentsProof, EnclosureProof

__all__ = ["block_witness_record", "components_record", "enclosure_record"]

COMPONENT_MARGIN = Fraction(1, 10**7)
"""A ``components`` record states a rate this much above its parts' largest (it must be strictly
above: the block-triangular assembly of docs/theory.md §3 holds for every γ above it)."""


def _bound(weights: Any, sigma: float | None, bandwidth: int | None) -> BoundProof | None:
    if sigma is not None:
        return BoundProof("cholesky", sigma=Fraction(sigma), bandwidth=bandwidth)
    if weights is None:
        return None
    return BoundProof("weights", tuple(int(w) for w in weights))


def enclosure_record(
    topology: str, analysis: Any, rate: float | None, delay: int | None = None
) -> CertificateRecord:
    """The ``enclosure`` record of one delay-free large topology (`auvform.large.LargeAnalysis`
    with the proofs of its symmetric blocks' ends), stating ``rate`` when the lower end is
    proven (else no rate: the verifier then proves the lower end positive from reachability).
    ``delay`` 0: the mode of the delay 0..0, whose reduced lift R_0 (d_max = 0) is P (10)."""
    real = analysis.real
    hi = lo = None
    if real is not None:
        hi = _bound(real.hi_weights, real.hi_sigma, real.bandwidth)
        lo = _bound(real.lo_weights, real.lo_sigma, real.bandwidth)
    gammas = (rate_below_one(rate),) if rate is not None and (real is None or lo) else ()
    proof = EnclosureProof(hi, lo, "exact" if analysis.blocks else "discs")
    mode = (ModeRef(topology, delay),)
    return CertificateRecord("enclosure", mode, delay, gammas, payload=proof)


def block_witness_record(
    sequence: Sequence[tuple[str, int | None]],
    d_max: int | None,
    followers: tuple[int, ...],
    vector: tuple[int, ...],
    growth: float,
) -> CertificateRecord | None:
    """A ``block-witness``: the periodic mode sequence (time order) growing at least ``growth``
    per step on the diagonal block of ``followers`` (a union of strongly connected components),
    or with ``vector`` an exact Rayleigh quotient of that (symmetric) block; the growth rounded
    down with enough digits to stay above 1 (None when it does not)."""
    g = rate_above_one(growth)
    if g is None:
        return None
    modes = tuple(ModeRef(t, d) for t, d in sequence)
    return CertificateRecord(
        "block-witness", modes, d_max, (g,), payload=BlockWitnessProof(followers, vector)
    )


def components_record(
    modes: Sequence[tuple[str, int | None]],
    d_max: int | None,
    parts: Sequence[tuple[tuple[int, ...], Any]],
) -> CertificateRecord | None:
    """A ``components`` record: per distinct strongly connected component its followers and
    either a `auvform.switching.QuadraticCertificate` of its family (on the component's reduced
    lifts of ``modes``) or ``"exact-schur"`` (its modes decided exactly). The record's rate is
    `COMPONENT_MARGIN` above the parts' largest, or none when a part states none or the sum
    reaches 1. None when a part is neither."""
    refs = tuple(ModeRef(t, d) for t, d in modes)
    subs = []
    for followers, sub in parts:
        if isinstance(sub, str) and sub == "exact-schur":
            rec = CertificateRecord("exact-schur", refs, d_max, ())
        elif sub is not None and hasattr(sub, "P"):
            rec = quadratic_record(sub, refs, d_max)
        else:
            return None
        subs.append((tuple(followers), rec))
    gammas = [r.gamma for _, r in subs]
    rate: tuple[Fraction, ...] = ()
    if all(g is not None for g in gammas):
        top = max(g for g in gammas if g is not None) + COMPONENT_MARGIN
        rate = (top,) if top < 1 else ()
    return CertificateRecord("components", refs, d_max, rate, payload=ComponentsProof(tuple(subs)))
