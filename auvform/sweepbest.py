"""The best certified point of a sweep: the searches behind `auvform.sweep.certify_best`.

`certify_best` (in `auvform.sweep`, which re-exports `CertifyBudget`) ranks the feasible grid
points by worst-case ρ and hands them here:

* `_certify_best_direct`: one mode, constant delay: `auvform.certification.certify` per
  candidate, in `_stride_order`, optionally on a Dask cluster (`auvform.cluster`);
* `_certify_best_switched`: a switched mode set (time-varying delay, topology switching): a
  product witness, the certificates already found re-verified, then one SDP per diagonal block
  of the SCC cascade (`auvform.pointcerts`), the best point tightened and confirmed by
  simulation (`_confirm_by_simulation`).

Work is counted in candidates and SDP solves, never seconds (`CertifyBudget`). This module
imports nothing of `auvform.sweep`, which imports it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from auvform import progress
from auvform.config import FleetConfig
from auvform.effort import count_advice
from auvform.pointcerts import TOL
from auvform.pointcerts import Point as _Point
from auvform.pointcerts import block_modes as _block_modes
from auvform.pointcerts import certify_blocks as _certify_blocks
from auvform.pointcerts import product_witness as _product_witness
from auvform.pointcerts import switched_modes as _switched_modes
from auvform.pointcerts import tighten as _tighten

if TYPE_CHECKING:
    from auvform.certification.evidence import CertifyResult
    from auvform.switching import QuadraticCertificate

__all__ = ["CertifyBudget", "RankedPoint"]

RankedPoint = dict[str, Any]
"""A ranked candidate: ``rank``, ``alpha``, ``beta``, ``T``, ``rho``, then what
`auvform.sweep.certify_best` finds (``verdict``, ``rate``, ``settling_time``, ``witness``,
``certificate``)."""


@dataclass(frozen=True)
class CertifyBudget:
    """How much work `certify_best` may spend, in work units (never seconds).

    ``candidates`` bounds the candidates examined, ``solves`` the SDP solves (each one Clarabel
    run on one diagonal block), ``patience`` the consecutive failed solves tolerated while looking
    for a better-ranked certified point. ``time_limit`` is an optional, explicit wall-clock limit
    in seconds: off by default; when it expires the result says so, because it then depends on
    the machine's speed.
    """

    candidates: int = 200
    solves: int = 40
    patience: int = 3
    time_limit: float | None = None


def _confirm_by_simulation(fleet: FleetConfig, rate: float, summary: str) -> CertifyResult:
    """`auvform.certification.confirm` (worst cases, every constant delay, random delays)
    applied to a verdict reached here; returns the confirmed `CertifyResult`."""
    from auvform.certification.confirm import confirm
    from auvform.certification.evidence import CertifyOptions, CertifyResult, Check

    g = fleet.gains
    pre = CertifyResult(
        file=fleet.path,
        name=fleet.name,
        verdict="certified",
        checks=(Check("switching", True, summary, {"gamma": rate}),),
        witness=None,
        message=summary,
        rate=rate,
        T=g.T,
        method="sweep: block-triangular cascade",
    )
    return confirm(fleet, pre, CertifyOptions(simulate=True))


def _stride_order(n: int, top: int) -> list[int]:
    stride = max(1, (n - top) // 10)
    return list(range(min(top, n))) + list(range(top, n, stride))


def _certify_best_direct(
    fleet: FleetConfig,
    ranked: list[RankedPoint],
    top: int,
    budget: CertifyBudget,
    clock: Callable[[], float],
    deadline: float | None,
    workers: Any = None,
) -> tuple[list[RankedPoint], RankedPoint | None, list[str]]:
    notes: list[str] = []
    tried = 0
    order = _stride_order(len(ranked), top)
    found: dict[int, tuple[str, str | None, float | None]] = {}
    for pos, i in enumerate(order):
        if tried >= budget.candidates:
            notes.append(count_advice(budget.candidates, "candidates"))
            break
        if deadline is not None and clock() > deadline:
            notes.append(
                f"explicit time limit of {budget.time_limit:g} s expired after {tried} "
                "candidates: this result depends on the machine's speed"
            )
            break
        tried += 1
        progress.tick("certifying sweep points", tried, budget.candidates)
        if i not in found:  # the next candidates, as many at once as there are workers
            at_once = 1 if workers is None else workers.threads
            batch = order[pos : pos + min(at_once, budget.candidates - tried + 1)]
            points = [(ranked[j]["alpha"], ranked[j]["beta"], ranked[j]["T"]) for j in batch]
            got = (
                workers.map(_direct_candidate, points)
                if workers is not None
                else (_direct_candidate(fleet, x) for x in points)
            )
            found.update(zip(batch, got))
        c = ranked[i]
        quick, confirmed, settling = found[i]
        c["verdict"] = quick
        if quick == "certified":
            assert confirmed is not None
            c["verdict"] = confirmed
            c["settling_time"] = settling
            if confirmed == "certified":
                if i >= top:
                    notes.append(
                        f"the {top} best points were not certified; the best certified one is "
                        f"rank {i + 1}"
                    )
                return ranked, dict(c), notes
    notes.append("no candidate tried could be certified; the best ranked point is reported")
    return ranked, None, notes


def _direct_candidate(
    fleet: FleetConfig, point: tuple[float, float, float]
) -> tuple[str, str | None, float | None]:
    """One candidate of `_certify_best_direct` (a task on a cluster): the quick verdict, and
    when certified the confirmed verdict and its settling time."""
    from auvform.certification import CertifyOptions, certify

    gains = fleet.with_gains(*point)
    r = certify(gains, CertifyOptions(simulate=False, quick=True))
    if r.verdict != "certified":
        return r.verdict, None, None
    confirmed = certify(gains, CertifyOptions(simulate=True))
    return r.verdict, confirmed.verdict, confirmed.settling_seconds


class _SwitchedSearch:
    """The state of `_certify_best_switched`'s search (internal, mutable): the candidates'
    block modes, the certificates found, the reused SDP cache, and the work spent."""

    def __init__(
        self,
        fleet: FleetConfig,
        ranked: list[RankedPoint],
        budget: CertifyBudget,
        clock: Callable[[], float],
        deadline: float | None,
    ) -> None:
        self.fleet, self.ranked, self.budget = fleet, ranked, budget
        self.clock, self.deadline = clock, deadline
        self.work = [0]  # SDP solves
        self.points: dict[int, _Point] = {}
        self.certs: dict[int, list[QuadraticCertificate]] = {}
        self.cache: list[list[np.ndarray]] | None = None
        self.examined = 0

    def point(self, i: int) -> _Point:
        if i not in self.points:
            c = self.ranked[i]
            modes = _switched_modes(self.fleet, c["alpha"], c["beta"], c["T"])
            self.points[i] = _block_modes(self.fleet, modes)
        return self.points[i]

    def out_of_time(self) -> bool:
        return self.deadline is not None and self.clock() > self.deadline

    def attempt(self, i: int) -> bool | None:
        """Decide candidate i: True certified, False not, None out of budget."""
        from auvform.switching import replay_growth

        fleet = self.fleet
        c = self.ranked[i]
        pt = self.point(i)
        if self.cache is None:
            self.cache = [[] for _ in pt.blocks]
        self.examined += 1
        progress.tick("certifying sweep points (SDP solves)", self.work[0], self.budget.solves)
        lower, seq = _product_witness(pt.full)
        if lower > 1.0 + TOL:
            from auvform.spectra import lifted_delay_matrix

            if fleet.delay is not None:
                full = [
                    lifted_delay_matrix(t, c["alpha"], c["beta"], c["T"], d, fleet.delay.max)
                    for t in fleet.topologies
                    for d in fleet.delay.values
                ]
            else:
                full = pt.full
            grows = replay_growth(full, list(seq))
            c["verdict"] = "rejected" if grows > 1.0 else "inconclusive"
            c["witness"] = {"sequence": list(seq), "growth": lower, "replayed_growth": grows}
            return False
        got, out = _certify_blocks(pt, self.cache, self.work, self.budget.solves)
        if got is None:
            if out:
                return None
            c["verdict"] = "inconclusive"
            return False
        self.certs[i] = got
        c["verdict"] = "certified"
        c["rate"] = float(max(v.gamma for v in got))
        return True

    def first(self, n: int, top: int) -> tuple[int | None, str]:
        """Rank order for the ``top`` best, then every tenth, until one is certified: the best
        (or None) and why the search stopped early ("time", "solves" or "")."""
        for i in _stride_order(n, top):
            if self.out_of_time():
                return None, "time"
            ok = self.attempt(i)
            if ok is None:
                return None, "solves"
            if ok:
                return i, ""
        return None, ""

    def improve(self, best: int) -> tuple[int, str]:
        """Better-ranked untried points, most tightly bounded by the known certificates first,
        until ``patience`` consecutive candidates fail: the best and why the search stopped."""
        from auvform.switching import verify_quadratic_certificate

        proxy: dict[int, float] = {}
        folded: set[int] = set()  # certificates already folded into `proxy`
        failures = 0
        while failures < self.budget.patience:
            if self.out_of_time():
                return best, "time"
            todo = [i for i in range(best) if "verdict" not in self.ranked[i]]
            if not todo:
                break
            for j in sorted(self.certs):
                if j in folded:
                    continue
                folded.add(j)
                for i in todo:
                    # the hardest block decides; the others are rarely the obstacle
                    pt = self.point(i)
                    c0 = int(np.argmax(pt.rho))
                    v = verify_quadratic_certificate(self.certs[j][c0].P, pt.blocks[c0])
                    g = math.inf if v is None else v.gamma
                    proxy[i] = min(proxy.get(i, math.inf), g)
            i = min(todo, key=lambda j: (proxy.get(j, math.inf), j))
            ok = self.attempt(i)
            if ok is None:
                return best, "solves"
            if ok:
                best, failures = i, 0
            else:
                failures += 1
        return best, ""


def _certify_best_switched(
    fleet: FleetConfig,
    ranked: list[RankedPoint],
    top: int,
    budget: CertifyBudget,
    clock: Callable[[], float],
    deadline: float | None,
) -> tuple[list[RankedPoint], RankedPoint | None, list[str]]:
    search = _SwitchedSearch(fleet, ranked, budget, clock, deadline)
    best, stopped = search.first(min(len(ranked), budget.candidates), top)
    if best is not None and not stopped:
        best, stopped = search.improve(best)
    notes: list[str] = []
    if stopped == "time":
        notes.append(
            f"explicit time limit of {budget.time_limit:g} s expired after {search.examined} "
            "candidates: this result depends on the machine's speed"
        )
    elif stopped == "solves":
        notes.append(count_advice(budget.solves, "SDP solves"))
    notes.append(
        f"examined {search.examined} candidates with {search.work[0]} SDP solves "
        "(block-triangular SCC cascade, certificates reused across candidates)"
    )
    if best is None:
        notes.append("no candidate tried could be certified; the best ranked point is reported")
        return ranked, None, notes
    return _confirm_best_switched(search, best, top, notes)


def _confirm_best_switched(
    search: _SwitchedSearch, best: int, top: int, notes: list[str]
) -> tuple[list[RankedPoint], RankedPoint | None, list[str]]:
    """Tighten the best point's bound by bisection and confirm it by simulation."""
    ranked, budget = search.ranked, search.budget
    c = ranked[best]
    pt = search.points[best]
    tight = _tighten(pt, search.certs[best], search.work, budget.solves + 8)
    rate = float(max(v.gamma for v in tight))
    c["rate"] = rate
    summary = (
        f"stable under every switching sequence: {len(pt.blocks)} diagonal block"
        f"{'s' if len(pt.blocks) > 1 else ''}, verified quadratic bound max γ = {rate:.6f}"
    )
    gains = search.fleet.with_gains(c["alpha"], c["beta"], c["T"])
    confirmed = _confirm_by_simulation(gains, rate, summary)
    c["verdict"] = confirmed.verdict
    c["settling_time"] = confirmed.settling_seconds
    c["certificate"] = {
        "method": "common quadratic Lyapunov function per diagonal block (SCC cascade)",
        "blocks": [int(b[0].shape[0]) for b in pt.blocks],
        "gammas": [float(v.gamma) for v in tight],
    }
    if best >= top:
        notes.append(
            f"the {top} best points were not certified; the best certified one is rank {best + 1}"
        )
    if confirmed.verdict != "certified":
        notes.append("the simulation did not confirm the best point (please report)")
        return ranked, None, notes
    return ranked, dict(c), notes
