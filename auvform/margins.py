"""Stability margins of a fleet file's gains: how much delay and how much gain error they survive.

Every number is a statement about verdicts at points actually tested; nothing is interpolated.
A point is *certified* when a verified certificate proves it, and each point is decided
cheapest first (`_Verdicts`):

* one switched system (a time-varying delay, or topologies switching without a dwell time):
  the certificates found at the points tested before are re-verified on this point's own
  modes, block by block over the strongly connected cascade (`auvform.pointcerts`, as `sweep`
  does), those of the nearest points first; only when none verifies is an SDP solved per block:
  the margin SDP first (its function lies deep inside the feasible set, so it verifies at
  more neighbours), then target SDPs (a work budget of SDP solves, never seconds). A mode unstable on its own, or a short switching product growing, is handed
  to `certify` (simulate=False), which proves the rejection; a point left without a
  certificate is *inconclusive* (no proof either way), and says so;
* anything else (a constant delay, a single mode, a dwell time): `certify` (simulate=False),
  whose exact deciders are cheap there;
* the file's own gains: as above, then `certify` if no certificate was found, so the verdict at
  the file's gains (and the exit code) is `certify`'s whenever the quick path does not prove it.

A re-verified certificate is a proof for the matrices it is verified on, wherever it was found
(`auvform.switching.verify_quadratic_certificate` checks it independently of the solver), so
a reused certificate is as sound as a new one. ``reuse=False`` (or a ``certify`` given by the
caller) calls `certify` at every point: the baseline `bench/margins.py` times against.

Delay margin
    The largest ``d_max`` for which the delay range [d_min, d_max] (time-varying, and constant)
    is still certified: the file's d_max, then the search limit, then bisection between them. Proven beyond the
    tested points: the delay sequences with values in [d_min, D'] are a subset of those in
    [d_min, D] for D' <= D, so a certificate at D covers every smaller d_max (for a constant
    delay: stable for each d in [d_min, D] covers each d in [d_min, D']). For a file without a
    delay section d_min = 0 (the nominal, undelayed loop is included).

Gain margins
    For each of α, β and T alone, and for all three jointly, the largest relative change δ
    (searched by doubling from 1/64, then bisection) such that the gains are certified at every
    tested point: x(1 − δ) and x(1 + δ) for one gain, the 8 corners of the box
    [α(1 ± δ)] × [β(1 ± δ)] × [T(1 ± δ)] jointly. That is "certified at every tested point and
    at the box corners", not "certified inside the box": the stable set of a switched or
    delayed loop need not be convex, and a bisection assumes nothing between its points.
    One exception is proven whole: a single undirected topology without delay, where Theorem 1
    is exact and closed-form (design notes §2: stable ⇔ λ_min > 0, β > αT and
    λ_max T (2β − αT) < 4 for the real spectrum of B + L); `theorem1_box_holds` checks the whole
    box with it (the inf of β − αT and the sup of T(2β − αT) over a box are explicit).

Example
-------
>>> from auvform.config import load
>>> m = margins(load("configs/paper-example-1.yaml"), steps=2, max_delay=2)
>>> m.verdict, m.gains[0].name
('certified', 'alpha')
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from auvform import progress
from auvform.config import Delay, FleetConfig

__all__ = [
    "MAX_SOLVES",
    "DelayMargin",
    "GainMargin",
    "Margins",
    "TestedPoint",
    "margins",
    "theorem1_box_holds",
]

MARGIN_SDP = "first"
"""When the margin SDP is asked at a point no known certificate proves (`certify_blocks`)."""

NEAREST = 6
"""Certificates of the nearest points tried at a new point (per block), before an SDP."""

MAX_SOLVES = 200
"""SDP solves (one per diagonal block) the margins may spend on points no known certificate
proves; past it such points are inconclusive, and the output says so."""

METHOD_GAINS = (
    "doubling of δ from 1/64, then bisection; certified at x(1 ± δ) (one gain) or at the 8 box "
    "corners (jointly)"
)
METHOD_DELAY = (
    "the file's d_max, then the search limit, then bisection between them; a certificate at "
    "D covers every d_max ≤ D (fewer delay sequences)"
)
METHOD_POINTS = (
    "each point by a verified certificate: one found at the nearest earlier points re-verified "
    "on its own modes, else new SDPs per diagonal block (the margin SDP first), else "
    "certify(simulate=False)"
)
METHOD_CERTIFY = "each point by certify(simulate=False)"


@dataclass(frozen=True)
class TestedPoint:
    """One point decided: gains, delay bound (None: none), verdict and how it was decided
    ("reused", "solved", "certify" or "search" — the last: no certificate found)."""

    alpha: float
    beta: float
    T: float
    delay: tuple[int, int, bool] | None
    verdict: str
    how: str


@dataclass(frozen=True)
class DelayMargin:
    """Largest certified d_max for delays in [d_min, d_max], time-varying or constant."""

    varying: bool
    d_min: int
    largest: int | None  # None: not certified even at the smallest d_max tried
    first_failed: int | None  # smallest d_max tested and not certified (None: limit reached)
    failed_verdict: str | None
    limit: int
    tested: tuple[tuple[int, str], ...]  # (d_max, verdict) in test order
    max_increase: int | None = None  # the age model of the file's delay (time-varying only)


@dataclass(frozen=True)
class GainMargin:
    """Largest relative change δ of one gain (or all jointly) certified at every tested point."""

    name: str  # "alpha", "beta", "T" or "joint"
    delta: float  # certified at every tested point with this δ and every smaller δ tested
    failed_delta: float | None  # smallest δ tested and not certified (None: up to the cap)
    failed_at: tuple[float, float, float] | None  # (α, β, T) of the first point not certified
    failed_verdict: str | None
    tested: tuple[tuple[float, bool], ...]  # (δ, all points certified)
    whole_box_proven: bool  # Theorem 1 closed form proves every point of the box (see module)


@dataclass(frozen=True)
class Margins:
    """The margins of one fleet file's gains."""

    file: str
    name: str
    alpha: float
    beta: float
    T: float
    verdict: str  # certify's verdict at the file's own gains
    delay: tuple[DelayMargin, ...]
    gains: tuple[GainMargin, ...]
    certify_calls: int
    method_gains: str = METHOD_GAINS
    method_delay: str = METHOD_DELAY
    method_points: str = METHOD_POINTS
    points: tuple[TestedPoint, ...] = ()  # every point decided, in order
    reused: int = 0  # points certified by a certificate found at another point
    solves: int = 0  # SDP solves spent on points no known certificate proved
    budget_spent: bool = False  # MAX_SOLVES reached: some points are inconclusive for it


def theorem1_box_holds(
    lam_min: float,
    lam_max: float,
    alpha: tuple[float, float],
    beta: tuple[float, float],
    T: tuple[float, float],
) -> bool:
    """Every (α, β, T) in the box is stable for every real λ in [λ_min, λ_max] (Theorem 1, no
    delay, one topology with real spectrum; design notes §2).

    Stable ⇔ λ > 0, β − αT > 0 and λ T (2β − αT) < 4 for every λ of the spectrum (the Jury
    conditions of Q_λ; the fourth, λ T (β − αT) < 2, follows from the third). Over the box,
    β − αT is smallest at (β_lo, α_hi, T_hi); T (2β − αT) = 2βT − αT² is largest at β_hi, α_lo
    and T = β_hi / α_lo clipped to [T_lo, T_hi] (a concave parabola in T); both bounds are
    attained, so the test is exact.
    """
    if lam_min <= 0:
        return False
    a_lo, a_hi = alpha
    b_lo, b_hi = beta
    t_lo, t_hi = T
    if not b_lo - a_hi * t_hi > 0:
        return False
    t_star = min(max(b_hi / a_lo, t_lo), t_hi)
    return bool(lam_max * (2 * b_hi * t_star - a_lo * t_star * t_star) < 4)


def _search_int(ok: Callable[[int], bool], start: int, limit: int) -> tuple[int | None, int | None]:
    """Largest n in [start, limit] with ok(n), assuming nothing: the start, then the limit (for
    a delay bound one test suffices when it passes: a certificate there covers every smaller
    bound), then bisection between them. Returns the largest passing value and the smallest
    failing one tested above it (None: the limit passed)."""
    if not ok(start):
        return None, start
    if limit <= start or ok(limit):
        return max(start, limit), None
    good, bad = start, limit
    while bad - good > 1:
        mid = (good + bad) // 2
        if ok(mid):
            good = mid
        else:
            bad = mid
    return good, bad


class _Verdicts:
    """Cached verdicts of the fleet at given gains and delay (the module docstring says how
    each point is decided), with the points decided, the certify calls, the reused
    certificates and the SDP solves counted; progress as "point k of at most K"."""

    def __init__(
        self,
        fleet: FleetConfig,
        cert: Callable[..., object],
        opts: object,
        reuse: bool,
        bound: int,
        max_solves: int = MAX_SOLVES,
    ) -> None:
        self.fleet, self.cert, self.opts, self.reuse = fleet, cert, opts, reuse
        self.bound, self.max_solves = bound, max_solves
        self.calls = 0
        self.reused = 0
        self.work = [0]  # SDP solves
        self.out_of_budget = False
        self.cache: dict[tuple[float, float, float, Delay | None], str] = {}
        self.points: list[TestedPoint] = []
        # certificates found so far, per delay bound (the block structure depends on it): per
        # block, (the point's log-gains, P)
        self.known: dict[Delay | None, list[list[tuple[np.ndarray, np.ndarray]]]] = {}

    def __call__(self, a: float, b: float, t: float, delay: Delay | None) -> str:
        key = (a, b, t, delay)
        if key not in self.cache:
            progress.tick(
                "margins: point {done} of at most {total}", len(self.points) + 1, self.bound
            )
            with progress.reporting(None):  # the points are the progress, not their inner phases
                verdict, how = self.decide(a, b, t, delay)
            self.cache[key] = verdict
            d = None if delay is None else (delay.min, delay.max, delay.varying)
            self.points.append(TestedPoint(a, b, t, d, verdict, how))
        return self.cache[key]

    def per_mode(self, fleet: FleetConfig, modes: list[np.ndarray]) -> tuple[str, str]:
        """A constant delay of one topology (or one mode): each mode on its own. A verified
        Lyapunov function per mode (`auvform.switching.lyapunov_certificate`) certifies;
        otherwise `certify` decides (its exact tests prove a rejection)."""
        from auvform.pointcerts import TOL
        from auvform.switching import lyapunov_certificate

        one = fleet.delay is None or (not fleet.delay.varying and len(fleet.topologies) == 1)
        if one and len(fleet.topologies) == 1:
            certs = [lyapunov_certificate(A) for A in modes]
            if all(c is not None and c.gamma < 1.0 - TOL for c in certs):
                return "certified", "lyapunov"
        return self.certify(fleet)

    def certify(self, fleet: FleetConfig) -> tuple[str, str]:
        self.calls += 1
        return str(self.cert(fleet, self.opts).verdict), "certify"  # type: ignore[attr-defined]

    def decide(self, a: float, b: float, t: float, delay: Delay | None) -> tuple[str, str]:
        fleet = self.fleet.with_gains(a, b, t).with_delay(delay)
        if not self.reuse:
            return self.certify(fleet)
        from auvform._threads import single_blas
        from auvform.pointcerts import (
            TOL,
            block_modes,
            certify_blocks,
            is_switched,
            product_witness,
            switched_modes,
        )

        if not is_switched(fleet):
            with single_blas():
                return self.per_mode(fleet, switched_modes(fleet, a, b, t))
        with single_blas():  # many small matrices
            pt = block_modes(fleet, switched_modes(fleet, a, b, t))
            if max(pt.rho) >= 1.0 - TOL:  # a mode unstable on its own: certify proves it
                return self.certify(fleet)
            here = np.log([a, b, t])
            known = self.known.setdefault(delay, [[] for _ in pt.blocks])
            # the certificates of the nearest points first (certify_blocks tries the list from
            # its end), a few per block: a far one rarely verifies, and each try costs
            view = [
                [
                    P
                    for _, P in sorted(k, key=lambda e: -float(np.abs(e[0] - here).sum()))[
                        -NEAREST:
                    ]
                ]
                for k in known
            ]
            sizes = [len(v) for v in view]
            solves = self.work[0]
            certs, out = certify_blocks(
                pt, view, self.work, self.max_solves, decide=False, margin=MARGIN_SDP
            )
            for k, v, n in zip(known, view, sizes):
                k.extend((here, P) for P in v[n:])  # the new certificates, found here
            if certs is not None:
                if self.work[0] == solves:
                    self.reused += 1
                    return "certified", "reused"
                return "certified", "solved"
            self.out_of_budget |= out
            if not self.points or product_witness(pt.full)[0] > 1.0 + TOL:
                # the file's own gains, or a product that grows: certify decides (and proves)
                return self.certify(fleet)
        return "inconclusive", "search"


def _delay_margins(
    fleet: FleetConfig, verdict: _Verdicts, gains: tuple[float, float, float], max_delay: int
) -> list[DelayMargin]:
    """The largest certified delay bound, time-varying then constant (`_search_int`)."""
    a0, b0, t0 = gains
    d_min = fleet.delay.min if fleet.delay is not None else 0
    start, limit = _delay_limit(fleet, max_delay)
    # the file's age model goes with the time-varying search: age sequences on [d_min, D] hold
    # those on every smaller range, so a certificate at D still covers every d_max ≤ D
    increase = fleet.delay.max_increase if fleet.delay is not None else None
    delay_out = []
    for varying in (True, False):
        tested: list[tuple[int, str]] = []

        def ok(D: int, varying: bool = varying, tested: list[tuple[int, str]] = tested) -> bool:
            d = (
                None
                if D == 0 and d_min == 0
                else Delay(d_min, D, varying, max_increase=increase if varying else None)
            )
            v = verdict(a0, b0, t0, d)
            tested.append((D, v))
            return v == "certified"

        largest, failed = _search_int(ok, max(start, d_min), limit)
        fv = next((v for D, v in tested if D == failed), None)
        delay_out.append(
            DelayMargin(
                varying,
                d_min,
                largest,
                failed,
                fv,
                limit,
                tuple(tested),
                increase if varying else None,
            )
        )
    return delay_out


def _real_spectrum(fleet: FleetConfig) -> tuple[float, float] | None:
    """The extreme eigenvalues of a delay-free fleet's single symmetric topology (real), else
    ``None``: where Theorem 1's box test proves a gain margin (`theorem1_box_holds`)."""
    real_single = (
        fleet.delay is None
        and len(fleet.topologies) == 1
        and bool(np.array_equal(fleet.topologies[0].adjacency, fleet.topologies[0].adjacency.T))
    )
    if not real_single:
        return None
    from auvform.topology import eigenvalues

    ev = np.real(eigenvalues(fleet.topologies[0]))
    return (float(ev.min()), float(ev.max()))


def _gain_points(
    name: str, delta: float, gains: tuple[float, float, float]
) -> list[tuple[float, float, float]]:
    """The gain points tested at relative change δ: both ends of one gain, or the 8 corners."""
    a0, b0, t0 = gains
    lo, hi = 1 - delta, 1 + delta
    if name == "alpha":
        return [(a0 * lo, b0, t0), (a0 * hi, b0, t0)]
    if name == "beta":
        return [(a0, b0 * lo, t0), (a0, b0 * hi, t0)]
    if name == "T":
        return [(a0, b0, t0 * lo), (a0, b0, t0 * hi)]
    return [(a0 * x, b0 * y, t0 * z) for x, y, z in itertools.product((lo, hi), repeat=3)]


def _gain_margin(
    name: str,
    fleet: FleetConfig,
    verdict: _Verdicts,
    gains: tuple[float, float, float],
    search: tuple[str, int, float],
    lam: tuple[float, float] | None,
) -> GainMargin:
    """One gain margin: δ doubled from 1/64 while every point passes, then ``steps`` bisection
    steps; proven over the whole box by Theorem 1 when ``lam`` is known."""
    base, steps, max_delta = search
    a0, b0, t0 = gains
    tested_g: list[tuple[float, bool]] = []
    failure: dict[float, tuple[tuple[float, float, float], str]] = {}

    def passes(delta: float) -> bool:
        for p in _gain_points(name, delta, gains):
            v = verdict(*p, fleet.delay)
            if v != "certified":
                failure[delta] = (p, v)
                tested_g.append((delta, False))
                return False
        tested_g.append((delta, True))
        return True

    good, bad = 0.0, None
    delta = 1 / 64
    if base == "certified":
        while bad is None and good < max_delta:
            d = min(delta, max_delta)
            if passes(d):
                good = d
                delta *= 2
            else:
                bad = d
        for _ in range(steps if bad is not None else 0):
            mid = (good + bad) / 2  # type: ignore[operator]
            if passes(mid):
                good = mid
            else:
                bad = mid
    fa = failure.get(bad) if bad is not None else None
    proven = False
    if lam is not None and good > 0:
        lo, hi = 1 - good, 1 + good
        box = {
            "alpha": ((a0 * lo, a0 * hi), (b0, b0), (t0, t0)),
            "beta": ((a0, a0), (b0 * lo, b0 * hi), (t0, t0)),
            "T": ((a0, a0), (b0, b0), (t0 * lo, t0 * hi)),
            "joint": ((a0 * lo, a0 * hi), (b0 * lo, b0 * hi), (t0 * lo, t0 * hi)),
        }[name]
        proven = theorem1_box_holds(lam[0], lam[1], *box)
    return GainMargin(
        name,
        good,
        bad,
        None if fa is None else fa[0],
        None if fa is None else fa[1],
        tuple(tested_g),
        proven,
    )


def _delay_limit(fleet: FleetConfig, max_delay: int) -> tuple[int, int]:
    """(start, limit) of the delay searches: from the file's d_max (0 without delay) up to
    ``max_delay``, within the lifted-dimension cap."""
    from auvform.limits import MAX_LIFTED

    start = fleet.delay.max if fleet.delay is not None else 0
    return start, max(start, min(max_delay, MAX_LIFTED // (2 * fleet.followers) - 1))


def _levels(max_delta: float) -> int:
    """Doubling levels of δ from 1/64 up to ``max_delta`` (the last one clipped to it)."""
    n, d = 1, 1 / 64
    while d < max_delta:
        d *= 2
        n += 1
    return n


def points_bound(fleet: FleetConfig, steps: int, max_delay: int, max_delta: float) -> int:
    """An upper bound on the points `margins` decides (the "of at most K" of its progress):
    the file's gains, two delay searches (`_search_int`: start, limit, bisection) and four
    gain searches (doubling levels and ``steps`` bisection steps, 2 points or 8 corners each)."""
    start, limit = _delay_limit(fleet, max_delay)
    d_min = fleet.delay.min if fleet.delay is not None else 0
    span = max(0, limit - max(start, d_min))
    delay = 2 * (span.bit_length() + 2)
    gains = (_levels(max_delta) + steps) * (2 + 2 + 2 + 8)
    return 1 + delay + gains


def margins(
    fleet: FleetConfig,
    steps: int = 5,
    max_delay: int = 8,
    max_delta: float = 0.9,
    certify: Callable[..., object] | None = None,
    reuse: bool = True,
    max_solves: int = MAX_SOLVES,
) -> Margins:
    """Delay and gain margins of the fleet's gains (the file's, with CLI overrides applied).

    ``steps`` bisection steps refine each gain margin after doubling; ``max_delay`` bounds the
    delay search (the lifted loop grows as 2n(d_max + 1)); ``max_delta`` caps δ (gains stay
    positive). Each point is decided as the module docstring says: certificates reused from
    earlier points first (``reuse``; off, or with a ``certify`` of the caller's, every point is
    a `certify` call), at most ``max_solves`` SDP solves. Deterministic: the tested points
    depend only on the verdicts, and the verdicts only on the fleet and these arguments.
    """
    from auvform.certification import CertifyOptions
    from auvform.certification import certify as run_certify

    g = fleet.gains
    if not g.complete():
        missing = next(k for k in ("alpha", "beta", "T") if getattr(g, k) is None)
        raise ValueError(f"{fleet.path}: gains.{missing} is missing (give it or --{missing})")
    a0, b0, t0 = float(g.alpha), float(g.beta), float(g.T)  # type: ignore[arg-type]
    verdict = _Verdicts(
        fleet,
        certify or run_certify,
        CertifyOptions(simulate=False),
        reuse and certify is None,
        points_bound(fleet, steps, max_delay, max_delta),
        max_solves,
    )
    base = verdict(a0, b0, t0, fleet.delay)
    delay_out = _delay_margins(fleet, verdict, (a0, b0, t0), max_delay)
    lam = _real_spectrum(fleet)
    gain_out = [
        _gain_margin(name, fleet, verdict, (a0, b0, t0), (base, steps, max_delta), lam)
        for name in ("alpha", "beta", "T", "joint")
    ]
    return Margins(
        file=fleet.path,
        name=fleet.name,
        alpha=a0,
        beta=b0,
        T=t0,
        verdict=base,
        delay=tuple(delay_out),
        gains=tuple(gain_out),
        certify_calls=verdict.calls,
        method_points=METHOD_POINTS if verdict.reuse else METHOD_CERTIFY,
        points=tuple(verdict.points),
        reused=verdict.reused,
        solves=verdict.work[0],
        budget_spent=verdict.out_of_budget,
    )
