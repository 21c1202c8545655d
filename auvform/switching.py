"""Switched linear systems x(k+1) = A_σ(k) x(k): witnesses and verified Lyapunov certificates.

Modes are closed-loop matrices: P of (10) per topology, the lifted Φ_d of controller (17) per
delay, or one per (topology, delay) pair. Stability under *arbitrary* switching is equivalent to
a joint spectral radius (JSR) below one (docs/theory.md §3). auvform brackets the JSR:

* **lower bound and witness**: max ρ(Π)^(1/k) over products Π of length k. A product above one
  is a destabilizing periodic sequence, reported in time order (first element acts first) and
  replayed on the matrices to measure its growth.
* **upper bound and certificate**: a common quadratic Lyapunov function P ≻ 0 with
  A_iᵀ P A_i ⪯ γ² P, found by SDP (cvxpy + Clarabel) and then *verified without the solver*:
  Cholesky P = L Lᵀ, γ = max_i ‖Lᵀ A_i L⁻ᵀ‖₂ plus a rounding margin. The solver's status is never
  evidence. Where no quadratic function works, the branch-and-bound of Gripenberg (1996) over
  products in the P-norm gives a sharper bound.

Between the bounds the honest answer is "inconclusive".

Example
-------
>>> import numpy as np
>>> from auvform.switching import analyze_switching
>>> A1 = np.array([[0.9, 1.0], [0.0, 0.9]])
>>> A2 = A1.T
>>> r = analyze_switching([A1, A2], ["a", "b"], max_depth=8)
>>> r.verdict, r.witness.sequence if r.witness else None
('unstable', ('a', 'b'))
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np

from auvform import progress, skipnotes
from auvform.dwell import (
    DwellCertificate,
    DwellResult,
    dwell_cycles,
    dwell_time_bound,
    run_witness,
    verify_dwell_certificate,
)
from auvform.effort import scaled
from auvform.growth import (
    FLOAT_PRODUCT,
    MAX_PROOF_WORK,
    _log_product,
    growth_proof,
    product,
    prove_cycle_growth,
    proven_growth,
    replay_growth,
)
from auvform.lmi.graphcert import verify_graph_certificate
from auvform.lmi.ipm import iteration_work
from auvform.lmi.solve import MAX_ITERATIONS, LyapunovGraph, solve_graph
from auvform.products import (
    DEFAULT_PRODUCT_WORK,
    EIG_UNITS,
    GREEDY_FACTOR,
    PRODUCT_SLACK,
    ProductSearch,
    beam_search,
    greedy_cycle,
    search_products,
)
from auvform.quadcert import (
    MAX_MARGIN_COST,
    MAX_SDP_COST,
    QuadraticCertificate,
    _dlyap,
    _pnorm_factor,
    _transform,
    lyapunov_certificate,
    sdp_cost,
    verify_quadratic_certificate,
)
from auvform.quadsdp import sdp_certificate

__all__ = [
    "DEFAULT_PRODUCT_WORK",
    "EIG_UNITS",
    "FLOAT_PRODUCT",
    "GREEDY_FACTOR",
    "MAX_LMI_WORK",
    "MAX_MARGIN_COST",
    "MAX_PROOF_WORK",
    "MAX_SDP_COST",
    "PRODUCT_SLACK",
    "DwellCertificate",
    "DwellResult",
    "ProductSearch",
    "QuadraticCertificate",
    "SwitchingAnalysis",
    "Witness",
    "analyze_switching",
    "beam_search",
    "cheap_certificate",
    "dwell_cycles",
    "dwell_time_bound",
    "greedy_cycle",
    "growth_proof",
    "lyapunov_certificate",
    "product",
    "prove_cycle_growth",
    "proven_growth",
    "replay_growth",
    "run_witness",
    "sdp_certificate",
    "sdp_cost",
    "search_products",
    "verify_dwell_certificate",
    "verify_quadratic_certificate",
]


MAX_LMI_WORK = 2e12
"""Largest work of the structured margin rounds (`auvform.lmi.solve.solve_graph`) asked where
the whole SDP is over `MAX_SDP_COST`, in `auvform.lmi.ipm.iteration_work` units (floating-point
operations up to a constant): at most four rounds for an 80-dimensional lift with seven modes,
one up to about 100 dimensions, none for 120 (bench/lmi.py: the 10-follower ring's one round,
80 dimensions, spent 2.3e11 in 13 s of one core). A count, never a clock."""


RECENTRE_BELOW = 1.01
"""A margin SDP whose function verifies between 1 and this is re-centred once (one more solve):
close enough that the next function is likely to verify below one."""


# --------------------------------------------------------------------------- analysis


@dataclass(frozen=True)
class Witness:
    """A destabilizing periodic switching sequence, in time order, with its growth proven."""

    sequence: tuple[Hashable, ...]
    indices: tuple[int, ...]
    growth: float  # ρ(Π)^(1/k), floating point
    proven_growth: float  # a lower bound on ρ(Π)^(1/k) > 1 proven by `proven_growth`
    replayed_growth: float  # measured over a long repetition on the replay matrices
    found_by: str = "product search"  # or "greedy cycle", "runs (beam search)"


@dataclass(frozen=True, eq=False)
class SwitchingAnalysis:
    """Bounds on the joint spectral radius of a mode set, with witness or certificate."""

    labels: tuple[Hashable, ...]
    rho: tuple[float, ...]
    lower: float
    upper: float
    verdict: str  # "stable", "unstable", "unknown"
    witness: Witness | None
    certificate: QuadraticCertificate | None
    upper_method: str
    search: ProductSearch
    solves: int
    seconds: float
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def gamma(self) -> float | None:
        return None if self.certificate is None else self.certificate.gamma


def _witness(
    mats: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    seq: Sequence[int],
    growth: float,
    replay: Sequence[np.ndarray] | None,
    found_by: str = "product search",
) -> Witness | None:
    from auvform._threads import single_blas

    got = growth_proof(mats, seq)
    if got is None:
        return None
    proven, how = got
    with single_blas():  # a replay is thousands of matrix–vector products
        replayed = replay_growth(replay or mats, seq)
        # the growth stated is ρ(Π)^(1/k) of this very product (a search may hand over a lower
        # bound of it, e.g. the proof's 0.9 of its logarithm): "×g per step" must be the rate
        logged = _log_product(mats, seq)
    if logged is not None and math.isfinite(logged[2]):
        growth = max(growth, proven, math.exp(logged[2] / len(seq)))
    return Witness(
        sequence=tuple(labels[i] for i in seq),
        indices=tuple(int(i) for i in seq),
        growth=growth,
        proven_growth=proven,
        replayed_growth=replayed,
        found_by=found_by if how == "periodic" else f"{found_by}; growth shown on {how}",
    )


CHEAP = "common quadratic Lyapunov function"


def cheap_certificate(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    hints: Sequence[tuple[np.ndarray, np.ndarray | None]] = (),
    tol: float = 1e-9,
) -> QuadraticCertificate | None:
    """The cheapest sufficient common quadratic function, tried before any SDP on the whole state.

    In order, each verified on *every* mode by `verify_quadratic_certificate` and kept only when
    its γ is below 1 − ``tol``: the discrete Lyapunov equation of the slowest mode (largest ρ;
    a few milliseconds), the given ``hints`` ((P, scale) pairs, scale None or the powers of
    two of `verify_quadratic_certificate`: candidate forms, e.g. the functions of similar
    fleets kept by `auvform.certcache`: a form that verifies is a proof whatever its origin),
    then the block-triangular assembly of `auvform.blockcert` when the modes' union pattern is
    block triangular (SDPs on the diagonal blocks only: for the paper's Example 3 a 12- and a
    6-dimensional block instead of the 24-dimensional lift). None when none verifies; the
    caller then asks the SDP on the whole state. No candidate is trusted, so the order can
    change only how tight the verified bound is, never what is certified (docs/theory.md §3).
    """
    if len(mats) < 2:
        return None
    N = mats[0].shape[0]
    worst = int(np.argmax(rhos))
    rho = float(rhos[worst])
    if rho < 1.0:
        for f in (0.5, 0.2):
            X = _dlyap(mats[worst], rho + f * (1.0 - rho))
            if X is None:
                continue
            cert = verify_quadratic_certificate(
                X, mats, method=f"{CHEAP} (Lyapunov equation of the slowest mode)"
            )
            if cert is not None and cert.gamma < 1.0 - tol:
                return cert
    for P, scale in hints:
        P = np.asarray(P, dtype=float)
        if P.shape != (N, N) or not np.all(np.isfinite(P)):
            continue
        if scale is not None and np.shape(scale) != (N,):
            continue
        cert = verify_quadratic_certificate(
            P, mats, method=f"{CHEAP} (a similar fleet's)", scale=scale
        )
        if cert is not None and cert.gamma < 1.0 - tol:
            return cert
    from auvform.blockcert import block_certificate

    cert = block_certificate(mats)
    if cert is not None and cert.gamma < 1.0 - tol:
        return cert
    return None


def _quadratic_upper(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    lower: float,
    quick: bool,
) -> tuple[QuadraticCertificate | None, int]:
    """A verified common quadratic Lyapunov function: the Lyapunov equation for one mode, SDPs
    for several (targets between the product lower bound and 1; one permissive one if quick);
    `analyze_switching` has tried `cheap_certificate` before."""
    if len(mats) == 1:
        single = lyapunov_certificate(mats[0], rhos[0])
        if single is not None:
            return single, 0
    gap = max(1.0 - lower, 1e-6)
    if lower >= 1:
        targets = [1.0]
    elif quick:
        targets = [lower + 0.98 * gap]
    else:
        targets = [lower + 0.5 * gap, lower + 0.9 * gap, 1 - 1e-7]
    return sdp_certificate(mats, targets)


def _margin_upper(
    mats: Sequence[np.ndarray], best: QuadraticCertificate | None, solves: int
) -> tuple[QuadraticCertificate | None, int]:
    """The margin SDP (`auvform.quadsdp.margin_certificate`), re-centred once on its function
    when that verified within `RECENTRE_BELOW` of one but not below it; its function if it
    verified below one, else ``best`` unchanged, and the solves spent."""
    from auvform.quadsdp import SdpWork, margin_certificate

    work = SdpWork()
    cert = margin_certificate(mats, work=work)
    if cert is not None and 1.0 <= cert.gamma < RECENTRE_BELOW and cert.scale is None:
        again = margin_certificate(mats, work=work, start=cert.P)
        if again is not None and again.gamma < cert.gamma:
            cert = again
    if cert is not None and cert.gamma < 1.0:  # only a certificate: a failed margin function
        best = cert  # would change the norm later witness searches run in
    return best, solves + work.solves


def _quadratic_bound(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    lower: float,
    bound: tuple[float, str],
    use_sdp: bool,
    quick: bool,
    notes: list[str],
    symmetries: Sequence[np.ndarray] = (),
) -> tuple[QuadraticCertificate | None, float, str, int]:
    """A verified common quadratic function and the upper bound it gives, with the SDP solves
    spent: the whole SDP when its cost (`sdp_cost`) is within `MAX_SDP_COST`, else the
    block-triangular assembly (`auvform.blockcert`), else the structured margin rounds
    (`_lmi_upper`, within `MAX_LMI_WORK`; a proven rate above one still bounds the growth),
    else nothing (said in ``notes``). ``symmetries`` (`auvform.symmetry`) come first there."""
    upper, upper_method = bound
    if not use_sdp:
        return None, upper, upper_method, 0
    N = mats[0].shape[0]
    cost = sdp_cost(N, len(mats))
    if cost <= MAX_SDP_COST:
        cert, solves = _quadratic_upper(mats, rhos, lower, quick)
        if not (cert is not None and cert.gamma < 1.0) and len(mats) > 1 and lower < 1.0:
            cert, solves = _margin_upper(mats, cert, solves)
        if cert is not None and cert.gamma < upper:
            return cert, cert.gamma, CHEAP, solves
        return cert, upper, upper_method, solves
    spent = [0]
    if symmetries and len(mats) > 1 and lower < 1.0:  # a symmetric fleet: block by block
        from auvform.symmetry import symmetric_quadratic

        got = symmetric_quadratic(mats, symmetries, MAX_LMI_WORK)
        if got is not None and got[0] is not None:
            g, how = got[0], "common quadratic Lyapunov function (symmetry blocks)"
            return (
                QuadraticCertificate(g.P[0], g.gamma, g.gammas, g.margin, how),
                g.gamma,
                how,
                got[1],
            )
    if (
        len(mats) > 1
    ):  # the whole SDP is out of reach; a block-triangular family's blocks may not be
        from auvform.blockcert import block_certificate

        cert = block_certificate(mats, solves=spent)
        if cert is not None and cert.gamma < upper:
            return cert, cert.gamma, cert.method, spent[0]
    lmi_cost = _lmi_round_work(N, len(mats))
    fits = lmi_cost <= scaled(MAX_LMI_WORK) and skipnotes.lmi_memory(N) <= skipnotes.LMI_MEMORY
    if fits and len(mats) > 1 and lower < 1.0:
        cert, solves, norm_bound = _lmi_upper(mats, spent[0])
        if cert is not None and cert.gamma < upper:
            return cert, cert.gamma, "common quadratic Lyapunov function", solves
        if norm_bound < upper:  # no Lyapunov function, but a quadratic norm bounds the growth
            return None, norm_bound, "a common quadratic norm, its rate above one", solves
        return None, upper, upper_method, solves
    if len(mats) > 1 and lower < 1.0:  # the knob that runs it, or why none does
        notes.append(skipnotes.lmi_skip_note(N, len(mats), lmi_cost, MAX_LMI_WORK))
    return None, upper, upper_method, spent[0]


def _lmi_round_work(N: int, modes: int) -> float:
    """Worst-case work of one round of `auvform.lmi.solve.solve_graph` on a common function."""
    return iteration_work(1, N, modes) * MAX_ITERATIONS


def _lmi_upper(
    mats: Sequence[np.ndarray], solves: int
) -> tuple[QuadraticCertificate | None, int, float]:
    """A common quadratic function by the structured margin rounds (`auvform.lmi`), each
    candidate verified by `auvform.lmi.graphcert.verify_graph_certificate` on the one-node
    graph (the proof of `verify_quadratic_certificate`, tried at rates closer to the computed
    one); stops at the first one proven below one. Returns its certificate (only one below one:
    a failed function would change the norm later witness searches run in), the solves spent
    (rounds) and the smallest rate proven for any candidate (inf if none; above one it still
    bounds the joint spectral radius)."""
    graph = LyapunovGraph.common(mats)
    found: list[QuadraticCertificate] = []
    bound = [math.inf]

    def check(Ps: tuple[np.ndarray, ...]) -> float:
        g = verify_graph_certificate(Ps, graph.edges)
        if g is None or not g.proven:
            return math.inf
        bound[0] = min(bound[0], g.gamma)
        if g.gamma < 1.0 and (not found or g.gamma < found[0].gamma):
            method = "lmi (structured interior point)"
            found[:] = [QuadraticCertificate(g.P[0], g.gamma, g.gammas, g.margin, method)]
        return g.gamma

    progress.tick_item("structured LMI solves", 1.0, [1.0])
    run = solve_graph(graph, check=check, stop_below=1.0, max_work=scaled(MAX_LMI_WORK))
    return (found[0] if found else None), solves + len(run.rounds), bound[0]


def _late_witness(
    mats: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    cert: QuadraticCertificate | None,
    lower: float,
    tol: float,
    max_work: float,
    replay_matrices: Sequence[np.ndarray] | None,
    notes: list[str],
) -> tuple[Witness | None, float]:
    """Witnesses branch and bound cannot reach: a greedy trajectory's resonant cycle
    (hundreds of steps, `greedy_cycle`), then products made of runs (`run_witness`). Returns
    the proven witness or None, and the lower bound raised by what was found."""
    from auvform._threads import single_blas

    usable = cert is not None and cert.scale is None  # a well-scaled P-norm only
    factor = _pnorm_factor(cert.P) if usable and cert is not None else None
    with single_blas():  # matrix–vector steps: BLAS threads would only wait on each other
        g, cycle = greedy_cycle(mats, max_work=GREEDY_FACTOR * max_work, norm_factor=factor)
    if g > lower:
        lower = g
        notes.append(
            f"a greedy trajectory settled into a cycle of {len(cycle)} steps growing "
            f"×{g:.6f} per step (a lower bound)"
        )
    if g > 1 + tol:
        witness = _witness(mats, labels, cycle, g, replay_matrices, "greedy cycle")
        if witness is not None:
            return witness, lower
    rw = run_witness([[A] for A in mats], 1, max_work=max_work)
    if rw is not None and rw[0] > 1 + tol:
        seq = tuple(i for (i, _m, t) in rw[1] for _ in range(t))
        witness = _witness(mats, labels, seq, rw[0], replay_matrices, "runs (beam search)")
        if witness is not None:
            return witness, max(lower, witness.proven_growth)
    return None, lower


def _deep_bounds(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    cert: QuadraticCertificate | None,
    lower: float,
    upper: float,
    upper_method: str,
    max_depth: int,
    max_work: float,
    tol: float,
) -> tuple[ProductSearch, float, float, str]:
    """Branch and bound to full depth, in the certificate's P-norm when there is one: a higher
    lower bound, and an upper bound only from a complete search (rounding margin added)."""
    norm_mats = None
    if cert is not None and cert.scale is None:  # a scaled P's own factor would be inaccurate
        L = _pnorm_factor(cert.P)
        if L is not None:
            norm_mats = [_transform(L, A) for A in mats]
    deep = search_products(
        mats,
        max_depth=max_depth,
        max_work=max_work,
        norm_matrices=norm_mats,
        theta=1 - PRODUCT_SLACK * 10 if norm_mats is not None else None,
        rhos=rhos,
    )
    lower = max(lower, deep.lower)
    margin = (0.0 if cert is None else cert.margin * deep.depth) + PRODUCT_SLACK
    if deep.complete and deep.upper + margin < upper:
        upper = deep.upper + margin
        upper_method = (
            f"products of length ≤ {deep.depth} in the "
            + ("Lyapunov P-norm" if norm_mats is not None else "spectral norm")
            + " (Gripenberg branch and bound)"
        )
    return deep, lower, upper, upper_method


def analyze_switching(
    matrices: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    *,
    tol: float = 1e-9,
    max_depth: int = 8,
    max_work: float = DEFAULT_PRODUCT_WORK,
    replay_matrices: Sequence[np.ndarray] | None = None,
    use_sdp: bool = True,
    quick: bool = False,
    rhos: Sequence[float] | None = None,
    hints: Sequence[tuple[np.ndarray, np.ndarray | None]] = (),
    symmetries: Sequence[np.ndarray] = (),
) -> SwitchingAnalysis:
    """Decide stability under arbitrary switching among ``matrices`` where the mathematics allows.

    ``stable`` needs a verified upper bound below 1 − tol; ``unstable`` a product whose growth
    above one is *proven* (`proven_growth`), replayed on ``replay_matrices`` (default: the same
    matrices). ``quick`` asks the SDP one permissive question (is there any γ < 1?) instead of
    also tightening γ. ``rhos``, the modes' spectral radii when the caller has them (from
    smaller matrices with the same nonzero spectrum), spare their eigenvalues. ``hints`` are
    candidate quadratic forms tried (and verified) before any SDP (`cheap_certificate`).
    ``symmetries``, state permutations commuting with every mode, split the structured solve
    into blocks (`auvform.symmetry`; re-checked there, the result verified whole). All
    budgets are work counts: the answer is the same on any machine. ``max_work`` is the
    product budget at effort 1: it is multiplied by the current `auvform.effort` factor, like
    every other budget here.
    """
    import time

    t0 = time.monotonic()  # reported, never used in a decision
    base_work = max_work
    max_work = scaled(max_work)
    mats = [np.asarray(A, dtype=float) for A in matrices]
    rhos = (
        tuple(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in mats)
        if rhos is None
        else tuple(float(r) for r in rhos)
    )
    notes: list[str] = []
    solves = 0
    # 0. the cheapest sufficient certificate, before any product: when one verifies, no witness
    # can exist and the modes' own ρ is the lower bound (the search statistics say so)
    lower0 = max(rhos)
    if (
        use_sdp
        and len(mats) > 1
        and lower0 < 1.0 - tol
        and sdp_cost(mats[0].shape[0], len(mats)) <= MAX_SDP_COST
    ):
        cheap = cheap_certificate(mats, rhos, hints, tol)
        if cheap is not None:
            worst = int(np.argmax(rhos))
            return SwitchingAnalysis(
                labels=tuple(labels),
                rho=rhos,
                lower=lower0,
                upper=cheap.gamma,
                verdict="stable",
                witness=None,
                certificate=cheap,
                upper_method=cheap.method,
                search=ProductSearch(lower0, (worst,), math.inf, 1, len(mats), True, "certificate"),
                solves=0,
                seconds=time.monotonic() - t0,
                notes=(),
            )
    # 1. a quick exhaustive look at short products: lower bound, maybe a witness
    quick_depth = max(1, min(max_depth, int(math.log(4096) / math.log(max(2, len(mats))))))
    search = search_products(mats, max_depth=quick_depth, max_work=max_work * 0.2, rhos=rhos)
    cert: QuadraticCertificate | None = None
    upper, upper_method = search.upper, "products in the spectral norm"
    lower = search.lower
    # 2. a common quadratic Lyapunov function
    cert, upper, upper_method, solves = _quadratic_bound(
        mats,
        rhos,
        lower,
        (upper, upper_method),
        use_sdp and lower <= 1 + tol,
        quick,
        notes,
        symmetries,
    )
    # 3. without any quadratic function (the whole SDP unaffordable), the greedy cycle first:
    # it costs matrix–vector products, where the deep search below costs N³ per product
    witness = None
    early = cert is None and sdp_cost(mats[0].shape[0], len(mats)) > MAX_SDP_COST
    if early and not upper < 1 - tol and not lower > 1 + tol and len(mats) > 1:
        witness, lower = _late_witness(
            mats, labels, cert, lower, tol, max_work, replay_matrices, notes
        )
    # 4. stronger bound / deeper witness search, in the certificate's norm if there is one
    if witness is None and not upper < 1 - tol and not lower > 1 + tol:
        deep, lower, upper, upper_method = _deep_bounds(
            mats, rhos, cert, lower, upper, upper_method, max_depth, max_work, tol
        )
        if deep.lower >= lower:
            search = deep if deep.depth >= search.depth or deep.lower > search.lower else search
        note = skipnotes.search_note(deep, base_work)
        if note is not None:
            notes.append(note)
    if witness is None and lower > 1 + tol:
        witness = _witness(mats, labels, search.best_sequence, lower, replay_matrices)
        if witness is None:
            notes.append(
                f"a product grows ×{lower:.6f} per step in floating point, but its growth could "
                "not be proven (numerically fragile)"
            )
    # 5. undecided: greedy cycles, then products made of runs (beyond branch and bound's reach)
    if witness is None and not early and not upper < 1 - tol and len(mats) > 1:
        witness, lower = _late_witness(
            mats, labels, cert, lower, tol, max_work, replay_matrices, notes
        )
    if upper < 1 - tol:
        verdict = "stable"
    elif witness is not None and witness.proven_growth > 1 + tol:
        verdict = "unstable"
    else:
        verdict = "unknown"
        witness = None
    return SwitchingAnalysis(
        labels=tuple(labels),
        rho=rhos,
        lower=lower,
        upper=upper,
        verdict=verdict,
        witness=witness,
        certificate=cert,
        upper_method=upper_method,
        search=search,
        solves=solves,
        seconds=time.monotonic() - t0,
        notes=tuple(notes),
    )
