"""The certified best point of a sweep whose points need the structured solver.

A fleet with two-way links and seconds of delay (the 6-follower line of bench/fleets/: a
42-dimensional reduced lift with five delay modes) is certified point by point only by a
common quadratic function found by the structured interior point (`auvform.lmi`): the dense SDP
of `auvform.quadsdp` costs more than `auvform.switching.MAX_SDP_COST` per iteration. The
candidates a sweep ranks first (smallest worst-case ρ over constant delays) are often exactly
the ones no quadratic function certifies for a time-varying delay: on that line the 200 best
points by ρ all have a best quadratic rate of 1.08 to 1.2, while the points certified lie
further down the ranking, towards the file's own gains. So the search here works on the whole
ranking (every exactly feasible grid point, from the sweep's ρ array) and on the grid's
geometry, spending structured-solver calls ("solves", counted, never timed):

1. **a first certified point**: the best-ranked point, then every tenth of the ranking
   (rank 1, then ranks top + 1 + k·⌊(n − top)/10⌋), until one is certified;
2. **a pattern search towards better ranks** from the best certified point c: poll the grid
   points c + s·u (u a unit step along α, β, T and the diagonals) ranked better than c, best
   rank first; the first one certified becomes c; when none is, halve s. It stops at s = 0,
   or when the budget is spent. The result is a certified point none of whose polled
   neighbours at the finest step is certified: a local optimum of the rank over the certified
   region (not a proof that no better point is certifiable, which the note says).

Every point is decided cheapest first: a product of at most 100 short products whose
ρ(Π)^(1/k) > 1 rejects it (replayed on the full lifts); otherwise, per diagonal block of its
SCC cascade (`auvform.pointcerts.block_modes`), the certificates of the nearest certified points
are **re-verified on this point's own matrices** (`auvform.lmi.graphcert.verify_graph_certificate`,
independently of the solver: a certificate is a proof for the matrices it is verified on,
wherever it came from), and only then one call of `auvform.lmi.solve.solve_graph` **warm
started** from the nearest certified point's function (``start=``, one round: `WARM_ROUNDS`; a
start is a coordinate system, never evidence), or, before any point is certified, from the
solver's preconditioner (a first round whose rate is above 1 + `FIRST_ROUND_CUT` goes no
further), its candidates verified the same way. Nothing the solver returns is trusted; a wrong
warm start or a failed round can only fail to certify.

Blocks whose dense SDP is within ``MAX_SDP_COST`` never come here: `auvform.sweep` keeps its
SDP search for them (the paper's fleets).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np

from auvform import progress
from auvform.effort import count_advice, scaled, scaled_count
from auvform.pointcerts import TOL, block_modes, product_witness, switched_modes

if TYPE_CHECKING:
    from auvform.config import FleetConfig
    from auvform.switching import QuadraticCertificate

__all__ = [
    "MAX_ROUNDS",
    "REUSE_NEAREST",
    "FrontierSearch",
    "heavy",
    "scaled_budget",
    "search_best",
]

MAX_ROUNDS = 2
"""Structured-solver rounds per solve from the preconditioner or an uncertified point's function
(the 6-follower line with the paper's gains: the first round verifies 1.0001, the second
0.99988, `auvform.lmi.solve`); a point without a quadratic function below one stops there."""
FIRST_ROUND_CUT = 0.1
"""A solve whose first round's floating-point rate exceeds 1 + FIRST_ROUND_CUT goes no further:
on the 6-follower line every point certified had a first-round rate of 1.002 to 1.006, every
point not certified 1.8 to 130 (a heuristic that can only lose a certificate, never make one)."""
WARM_ROUNDS = 1
"""Rounds of a solve warm started from a certified neighbour's function: on the 6-follower line
every point such a start certified, it certified in the first round (a second round only
confirmed a failure, at twice the cost)."""
REUSE_NEAREST = 3
"""Certified points, nearest on the grid first, whose certificates are re-verified at a point
before it is solved."""
_B = TypeVar("_B")
TIGHTEN_ROUNDS = 3
"""Re-centred rounds that tighten the best point's rate (its settling time) once it is found."""


def scaled_budget(budget: _B) -> _B:
    """A `auvform.sweep.CertifyBudget` with its counts (candidates, solves) times the current
    ``--effort`` factor (`auvform.effort.scaled_count`); its time limit, a clock, unchanged."""
    import dataclasses

    b: Any = budget
    return cast(
        "_B",
        dataclasses.replace(
            b, candidates=scaled_count(b.candidates), solves=scaled_count(b.solves)
        ),
    )


def heavy(fleet: FleetConfig, c: dict[str, Any]) -> bool:
    """Whether some diagonal block of candidate ``c``'s modes has a dense SDP over
    `auvform.switching.MAX_SDP_COST` (a choice of method, not a budget: the structured solver
    is faster there)."""
    from auvform.switching import MAX_SDP_COST, sdp_cost

    blocks = block_modes(fleet, switched_modes(fleet, c["alpha"], c["beta"], c["T"])).blocks
    return any(sdp_cost(b[0].shape[0], len(b)) > MAX_SDP_COST for b in blocks)


@dataclass
class _Seen:
    """What is known at one grid point: its verdict, its certificates (one per block) and the
    function per block a warm start may begin from (a certified point's own)."""

    verdict: str
    certs: list[QuadraticCertificate] | None = None
    start: list[np.ndarray | None] = field(default_factory=list)


class FrontierSearch:
    """The search of the module doc (internal state: points seen, solves spent).

    ``ranked`` are the sweep's candidates (dicts with rank, alpha, beta, T, rho) and
    ``result`` its `auvform.sweep.SweepResult`; with the ρ array kept, every feasible grid point
    is in the ranking, else the candidates only. ``reuse`` False certifies every point from
    scratch (no neighbour's certificate, no warm start): the naive baseline of bench/tune.py.
    """

    def __init__(
        self,
        fleet: FleetConfig,
        result: Any,
        ranked: list[dict[str, Any]],
        solves: int,
        out_of_time: Callable[[], bool],
        reuse: bool = True,
    ) -> None:
        self.fleet, self.result, self.ranked = fleet, result, ranked
        self.max_solves = solves
        self.out_of_time = out_of_time
        self.reuse = reuse  # False: every point from scratch (the naive baseline of bench/)
        self.solves = 0
        self.examined = 0
        self.reused = 0
        self.seen: dict[tuple[int, int, int], _Seen] = {}
        self.points: dict[tuple[int, int, int], Any] = {}
        self._entries: dict[tuple[int, int, int], dict[str, Any]] = {}
        self._order, self._rank_of = self._ranking()
        self.stopped = ""

    # ------------------------------------------------------------------ the ranking

    def _index(self, c: dict[str, Any]) -> tuple[int, int, int]:
        g = self.result.grid
        return (
            int(np.argmin(np.abs(g.alpha - c["alpha"]))),
            int(np.argmin(np.abs(g.beta - c["beta"]))),
            int(np.argmin(np.abs(g.T - c["T"]))),
        )

    def _ranking(self) -> tuple[list[tuple[int, int, int]], dict[tuple[int, int, int], int]]:
        """Grid indices in rank order: the candidates (their ranks), then, with the ρ array,
        every other feasible point by ρ (then index) with ρ at most the margin's bound."""
        order = [self._index(c) for c in self.ranked]
        known = set(order)
        rho = self.result.rho
        if rho is not None and order:
            limit = 1.0 - float(getattr(self.result, "margin", 0.0))
            flat = rho.ravel()
            ok = np.nonzero(np.isfinite(flat) & (flat < 1.0) & (flat <= limit))[0]
            ok = ok[np.argsort(flat[ok], kind="stable")]
            for k in ok:
                ix = tuple(int(v) for v in np.unravel_index(int(k), rho.shape))
                if ix not in known:
                    order.append(ix)  # type: ignore[arg-type]
                    known.add(ix)  # type: ignore[arg-type]
        return order, {ix: r for r, ix in enumerate(order)}

    def entry(self, ix: tuple[int, int, int]) -> dict[str, Any]:
        """The ranked dict of grid point ``ix`` (a candidate's own, or a new one)."""
        r = self._rank_of[ix]
        if r < len(self.ranked):
            return self.ranked[r]
        if ix in self._entries:  # examined: the dict the results are written into
            return self._entries[ix]
        g = self.result.grid
        assert self.result.rho is not None  # only the array extends the ranking
        return {
            "rank": r + 1,
            "alpha": float(g.alpha[ix[0]]),
            "beta": float(g.beta[ix[1]]),
            "T": float(g.T[ix[2]]),
            "rho": float(self.result.rho[ix]),
        }

    def extended(self) -> list[dict[str, Any]]:
        """The candidates, then the examined points beyond them, in rank order."""
        extra = [
            self._entries[ix]
            for ix in sorted(self._entries, key=lambda ix: self._rank_of[ix])
            if self._rank_of[ix] >= len(self.ranked)
        ]
        return self.ranked + extra

    # ------------------------------------------------------------------ one point

    def point(self, ix: tuple[int, int, int]) -> Any:
        if ix not in self.points:
            c = self.entry(ix)
            self.points[ix] = block_modes(
                self.fleet, switched_modes(self.fleet, c["alpha"], c["beta"], c["T"])
            )
        return self.points[ix]

    def _nearest(self, ix: tuple[int, int, int], certified: bool) -> list[tuple[int, int, int]]:
        """Examined points (certified ones only, or any with a function), nearest first."""
        pool = [
            j
            for j, s in self.seen.items()
            if j != ix
            and (s.certs is not None if certified else any(p is not None for p in s.start))
        ]
        return sorted(pool, key=lambda j: (sum((a - b) ** 2 for a, b in zip(ix, j)), j))

    def attempt(self, ix: tuple[int, int, int]) -> bool | None:
        """Decide grid point ``ix``: True certified, False not, None out of budget (or time)."""
        if ix in self.seen:
            return self.seen[ix].verdict == "certified"
        if self.out_of_time():
            self.stopped = "time"
            return None
        c = self.entry(ix)
        self._entries[ix] = c
        pt = self.point(ix)
        self.examined += 1
        progress.tick("certifying sweep points (structured solves)", self.solves, self.max_solves)
        lower, seq = product_witness(pt.full)
        if lower > 1.0 + TOL:
            self._reject(ix, c, seq, lower)
            return False
        seen = _Seen("inconclusive", None, [None] * len(pt.blocks))
        certs: list[QuadraticCertificate | None] = [None] * len(pt.blocks)
        order = sorted(range(len(pt.blocks)), key=lambda b: -pt.rho[b])
        for b in order:
            if pt.same_as[b] != b:
                continue
            got = self._reuse(ix, b, pt.blocks[b])
            if got is None:
                if self.solves >= self.max_solves:
                    self.stopped = "solves"
                    return None
                got, seen.start[b] = self._solve(ix, b, pt.blocks[b])
            else:
                seen.start[b] = got.P
            if got is None:
                c["verdict"] = "inconclusive"
                self.seen[ix] = seen
                return False
            certs[b] = got
        done = [
            certs[b] if certs[b] is not None else certs[pt.same_as[b]] for b in range(len(certs))
        ]
        seen.verdict, seen.certs = "certified", [x for x in done if x is not None]
        self.seen[ix] = seen
        c["verdict"] = "certified"
        c["rate"] = float(max(v.gamma for v in seen.certs))
        return True

    def _reject(self, ix: tuple[int, int, int], c: dict[str, Any], seq: Any, lower: float) -> None:
        from auvform.spectra import lifted_delay_matrix
        from auvform.switching import replay_growth

        fleet = self.fleet
        if fleet.delay is not None:
            full = [
                lifted_delay_matrix(t, c["alpha"], c["beta"], c["T"], d, fleet.delay.max)
                for t in fleet.topologies
                for d in fleet.delay.values
            ]
        else:
            full = self.point(ix).full
        grows = replay_growth(full, list(seq))
        c["verdict"] = "rejected" if grows > 1.0 else "inconclusive"
        c["witness"] = {"sequence": list(seq), "growth": lower, "replayed_growth": grows}
        self.seen[ix] = _Seen(c["verdict"])

    def _reuse(
        self, ix: tuple[int, int, int], b: int, blk: list[np.ndarray]
    ) -> QuadraticCertificate | None:
        """The certificate of one of the `REUSE_NEAREST` nearest certified points, verified on
        this block's own matrices, or None (re-verified here, never trusted)."""
        for j in self._nearest(ix, certified=True)[:REUSE_NEAREST] if self.reuse else []:
            certs = self.seen[j].certs
            assert certs is not None
            got = _verified([certs[b].P], blk, "re-verified at a neighbouring point")
            if got is not None:
                self.reused += 1
                return got
        return None

    def _solve(
        self, ix: tuple[int, int, int], b: int, blk: list[np.ndarray]
    ) -> tuple[QuadraticCertificate | None, np.ndarray | None]:
        """One structured solve on block ``b`` (module doc: from the nearest certified point's
        function, else from the preconditioner): its certificate (verified) or None, and its
        best function."""
        from auvform.lmi import LyapunovGraph, solve_graph
        from auvform.switching import MAX_LMI_WORK

        start, rounds = None, MAX_ROUNDS
        # the nearest certified point's function (one round), else from the preconditioner: an
        # uncertified point's function is a worse start (on the 6-follower line the first
        # certified point of the ranking's tenths failed from its neighbour's, not afresh)
        for j in self._nearest(ix, certified=True) if self.reuse else []:
            P = self.seen[j].start[b] if b < len(self.seen[j].start) else None
            if P is not None and P.shape == blk[0].shape:
                start, rounds = [P], WARM_ROUNDS
                break
        graph = LyapunovGraph.common(blk)
        found: list[QuadraticCertificate] = []

        def check(Ps: tuple[np.ndarray, ...]) -> float:
            got = _verified(list(Ps), blk, "lmi (structured interior point), warm start")
            if got is None:
                return math.inf
            if not found or got.gamma < found[0].gamma:
                found[:] = [got]
            return got.gamma

        self.solves += 1
        budget = scaled(MAX_LMI_WORK)

        def run(begin: list[np.ndarray] | None, k: int, work: float) -> Any:
            return solve_graph(
                graph, start=begin, check=check, stop_below=1.0 - TOL, max_work=work, max_rounds=k
            )

        if rounds == WARM_ROUNDS:
            try:
                got = run(start, rounds, budget)
                best = found[0] if found and found[0].gamma < 1.0 - TOL else None
                assert start is not None  # a certified neighbour's function
                fn = got.functions[0] if got.functions is not None else start[0]
                return best, fn
            except ValueError:  # not positive definite here: from the preconditioner
                start = None
        # one round, unchecked (its function is kept even when it does not verify), then the
        # rest only when its rate is within FIRST_ROUND_CUT of one
        try:
            one = solve_graph(graph, start=start, max_work=budget, max_rounds=1)
        except ValueError:
            one = solve_graph(graph, max_work=budget, max_rounds=1)
        if one.functions is None:
            return None, start[0] if start else None
        fn = one.functions[0]
        if check(one.functions) >= 1.0 - TOL and one.rate <= 1.0 + FIRST_ROUND_CUT:
            more = run(list(one.functions), MAX_ROUNDS - 1, budget - one.work)
            if more.functions is not None:
                fn = more.functions[0]
        best = found[0] if found and found[0].gamma < 1.0 - TOL else None
        return best, fn

    # ------------------------------------------------------------------ the search

    def first(self, top: int) -> tuple[int, int, int] | None:
        """The best-ranked point, then every tenth of the ranking from rank ``top`` + 1, until
        one is certified (None: none was, or the budget or time ran out: `stopped`). Not the
        ``top`` best one by one: on these fleets they are rarely certifiable (module doc), and
        the pattern search climbs back towards them from the first certified point."""
        n = len(self._order)
        stride = max(1, (n - top) // 10)
        ranks: list[int] = [0, *range(max(1, top), n, stride)]
        for r in ranks:
            ix = self._order[r]
            got = self.attempt(ix)
            if got is None:
                return None
            if got:
                return ix
        return None

    def improve(self, best: tuple[int, int, int]) -> tuple[int, int, int]:
        """The pattern search of the module doc from ``best``; the best certified point."""
        g = self.result.grid
        shape = (g.alpha.size, g.beta.size, g.T.size)
        step = max(1, max(shape) // 4)
        units = [
            u
            for u in ((da, db, dt) for da in (-1, 0, 1) for db in (-1, 0, 1) for dt in (-1, 0, 1))
            if any(u) and all(shape[k] > 1 or u[k] == 0 for k in range(3))
        ]
        while step >= 1:
            polls: list[tuple[int, int, int]] = []
            for u in units:
                ix = (best[0] + step * u[0], best[1] + step * u[1], best[2] + step * u[2])
                if ix in self._rank_of and self._rank_of[ix] < self._rank_of[best]:
                    polls.append(ix)
            polls.sort(key=lambda ix: self._rank_of[ix])
            moved = False
            for ix in polls:
                got = self.attempt(ix)
                if got is None:
                    return best
                if got:
                    best, moved = ix, True
                    break
            if not moved:
                step //= 2
        return best

    def tighten(self, best: tuple[int, int, int]) -> list[QuadraticCertificate]:
        """Re-centred rounds from the best point's functions (`TIGHTEN_ROUNDS`, one solve per
        block): a smaller verified rate, for an honest settling time."""
        from auvform.lmi import LyapunovGraph, solve_graph
        from auvform.switching import MAX_LMI_WORK

        seen = self.seen[best]
        assert seen.certs is not None
        pt = self.point(best)
        out = list(seen.certs)
        rate = max(v.gamma for v in out)
        for b in range(len(pt.blocks)):
            if pt.same_as[b] != b or out[b].gamma < rate or self.solves >= self.max_solves + 1:
                continue
            blk = pt.blocks[b]
            better: list[QuadraticCertificate] = []

            def check(
                Ps: tuple[np.ndarray, ...],
                blk: list[np.ndarray] = blk,
                better: list[QuadraticCertificate] = better,
            ) -> float:
                got = _verified(list(Ps), blk, "lmi (structured interior point), re-centred")
                if got is None:
                    return math.inf
                if not better or got.gamma < better[0].gamma:
                    better[:] = [got]
                return got.gamma

            self.solves += 1
            solve_graph(
                LyapunovGraph.common(blk),
                start=[out[b].P],
                check=check,
                max_work=scaled(MAX_LMI_WORK),
                max_rounds=TIGHTEN_ROUNDS,
            )
            if better and better[0].gamma < out[b].gamma:
                out[b] = better[0]
        for b in range(len(out)):
            if pt.same_as[b] != b:
                out[b] = out[pt.same_as[b]]
        seen.certs = out
        return out


def _verified(
    Ps: list[np.ndarray], blk: list[np.ndarray], method: str
) -> QuadraticCertificate | None:
    """A common quadratic function proven below one on these very matrices (the rigorous rate
    of `auvform.lmi.graphcert.verify_graph_certificate`, the proof of
    `auvform.switching.verify_quadratic_certificate`), or None."""
    from auvform.lmi import LyapunovGraph, verify_graph_certificate
    from auvform.switching import QuadraticCertificate

    g = verify_graph_certificate(Ps, LyapunovGraph.common(blk).edges, method)
    if g is None or not g.proven or not g.gamma < 1.0 - TOL:
        return None
    return QuadraticCertificate(g.P[0], g.gamma, g.gammas, g.margin, method)


def search_best(
    fleet: FleetConfig,
    result: Any,
    ranked: list[dict[str, Any]],
    top: int,
    limits: tuple[int, Callable[[], float], float | None],
    confirm: Callable[[FleetConfig, float, str], Any],
) -> tuple[list[dict[str, Any]], dict[str, Any] | None, list[str]]:
    """`FrontierSearch.first`, `~FrontierSearch.improve` and `~FrontierSearch.tighten`, then
    the best point confirmed by simulation (``confirm(fleet, rate, summary)``, a
    `CertifyResult`): (the ranked points with the examined ones beyond the candidates, the best
    certified point or None, notes). ``limits`` are (the budget of structured solves,
    ``sweep --budget`` times ``--effort``: `scaled_budget`; the clock; the explicit deadline or
    None).
    """
    solves, clock, deadline = limits
    search = FrontierSearch(
        fleet,
        result,
        ranked,
        solves,
        lambda: deadline is not None and clock() > deadline,
    )
    notes: list[str] = []
    best = search.first(top)
    if best is not None and not search.stopped:
        best = search.improve(best)
    if search.stopped == "time":
        notes.append(
            f"explicit time limit expired after {search.examined} points: this result depends "
            "on the machine's speed"
        )
    elif search.stopped == "solves":
        notes.append(count_advice(search.max_solves, "structured solves"))
    notes.append(
        f"examined {search.examined} point{'s' if search.examined != 1 else ''} with "
        f"{search.solves} structured solve{'s' if search.solves != 1 else ''} "
        f"({search.reused} block certificates were a neighbour's, re-verified on the point's "
        "own modes; solves warm started from the nearest certified point's function)"
    )
    ranked_out = search.extended()
    if best is None:
        notes.append("no candidate tried could be certified; the best ranked point is reported")
        return ranked_out, None, notes
    certs = search.tighten(best)
    c = search.entry(best)
    pt = search.point(best)
    rate = float(max(v.gamma for v in certs))
    c["rate"] = rate
    summary = (
        f"stable under every switching sequence: {len(pt.blocks)} diagonal block"
        f"{'s' if len(pt.blocks) > 1 else ''}, verified quadratic bound max γ = {rate:.6f}"
    )
    confirmed = confirm(fleet.with_gains(c["alpha"], c["beta"], c["T"]), rate, summary)
    c["verdict"] = confirmed.verdict
    c["settling_time"] = confirmed.settling_seconds
    c["certificate"] = {
        "method": "common quadratic Lyapunov function per diagonal block (SCC cascade), "
        "structured interior point",
        "blocks": [int(b[0].shape[0]) for b in pt.blocks],
        "gammas": [float(v.gamma) for v in certs],
    }
    if c["rank"] > 1:
        tried = sum(1 for j in search.seen if search._rank_of[j] < c["rank"] - 1)
        notes.append(
            f"the best certified point found is rank {c['rank']} ({tried} better-ranked points "
            "were tried and not certified): "
            + (
                "where the budget stopped the search, not a local optimum"
                if search.stopped
                else "a local optimum of the rank over the certified region (no grid neighbour "
                "ranked better was certified), not a proof that none is"
            )
        )
    if confirmed.verdict != "certified":
        notes.append("the simulation did not confirm the best point (please report)")
        return ranked_out, None, notes
    return ranked_out, dict(c), notes
