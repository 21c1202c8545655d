"""An independent truth for auvform's verdicts: exact single-mode tests and dwell-respecting products.

This module re-derives, from the equations alone (docs/adversarial.md §2), everything needed to
judge a verdict of ``auvform certify``; it never imports ``auvform.switching``,
``auvform.spectra``, ``auvform.exact`` or ``auvform.topology``. Only the last section ("the
system under test") imports ``auvform.config`` and ``auvform.certify``, lazily, to *run* auvform.

* **Fleets** are plain `Spec` values (followers, topologies as leader lists and receive edges, the
  gains as the decimal strings written in the file, dwell, delay bound), rendered to YAML with
  `Spec.to_yaml` and read back with `spec_from_yaml`.
* **Matrices**: P of (10) and the lifted loop Φ_d of controller (17), built in exact rationals
  (python-flint ``fmpq_mat``) from the decimals of the file.
* **Single modes** are decided exactly: the characteristic polynomial in rationals, its
  squarefree part, and a Schur–Cohn recursion written here (`schur_stable`). The spectral radius
  is bracketed by certified root isolation (arb balls), so a defective mode (a Jordan block of
  B + L, e.g. a directed chain) is no harder than any other.
* **Switched modes**: a beam search over *runs* (`search_witness`), each run of one topology at
  least ``dwell`` samples long, so every product it forms respects the dwell time when repeated
  cyclically. Candidates found in floating point are re-verified in exact (or high-precision
  interval) arithmetic: ρ(Π) > 1 proven is an oracle witness. The search gives lower bounds only.
* **Witness checks** (`check_witness`): a rejection's witness must replay (growth > 1, proven) and
  respect the file (topologies of the file, dwell counted cyclically, delays in [min, max], one
  delay value when the delay is constant).
* `judge` combines the above into findings per fleet; `generate` draws adversarial fleets.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import random
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import yaml
from flint import arb_mat, ctx, fmpq, fmpq_mat, fmpq_poly, fmpz_mat

__all__ = [
    "Finding",
    "Spec",
    "Topo",
    "Truth",
    "check_witness",
    "generate",
    "judge",
    "mode_truth",
    "search_witness",
    "spec_from_yaml",
    "truth",
]

# --------------------------------------------------------------------------- fleets


@dataclass(frozen=True)
class Topo:
    """One topology: followers (1-based) linked to the leader, receive edges (i, j): i ← j."""

    name: str
    leader: tuple[int, ...]
    edges: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class Spec:
    """A fleet file, as the oracle reads it. Gains are decimal strings (exact as written)."""

    name: str
    n: int
    topologies: tuple[Topo, ...]
    alpha: str
    beta: str
    T: str
    dwell: int | None = None
    delay: tuple[int, int, bool] | None = None  # (min, max, varying)
    family: str = "random"

    @property
    def delays(self) -> tuple[int, ...]:
        return () if self.delay is None else tuple(range(self.delay[0], self.delay[1] + 1))

    @property
    def constant_delay(self) -> bool:
        """The delay is one (unknown) value for all time: not varying, or min == max."""
        return self.delay is not None and (not self.delay[2] or self.delay[0] == self.delay[1])

    @property
    def effective_dwell(self) -> int:
        """Samples each topology run lasts at least (1 = arbitrary switching)."""
        if self.dwell is None or len(self.topologies) < 2:
            return 1
        return self.dwell

    @property
    def exactly_decidable(self) -> bool:
        """One topology and no time-varying delay: stable ⇔ every single mode is Schur."""
        return len(self.topologies) == 1 and (self.delay is None or self.constant_delay)

    def to_yaml(self) -> str:
        lines = [
            "version: 1",
            f"name: {self.name}",
            f"followers: {self.n}",
            "topologies:",
        ]
        for t in self.topologies:
            edges = ", ".join(f"[{i}, {j}]" for i, j in t.edges)
            lines += [
                f"  - name: {t.name}",
                f"    leader: [{', '.join(map(str, t.leader))}]",
                f"    edges: [{edges}]",
            ]
        lines.append(f"gains: {{alpha: {self.alpha}, beta: {self.beta}, T: {self.T}}}")
        if self.dwell is not None:
            lines.append(f"switching: {{dwell: {self.dwell}}}")
        if self.delay is not None:
            lo, hi, v = self.delay
            lines.append(f"delay: {{min: {lo}, max: {hi}, varying: {'true' if v else 'false'}}}")
        return "\n".join(lines) + "\n"


def _dec(x: Any) -> str:
    """The decimal a YAML scalar was written as (PyYAML's float is the shortest repr)."""
    if isinstance(x, str):
        return x
    return repr(float(x)) if isinstance(x, float) else str(x)


def spec_from_yaml(text: str, family: str = "file") -> Spec:
    """Read the subset of the fleet format the oracle needs (leader lists or links, edges or
    adjacency, gains, dwell, delay), with PyYAML's safe loader: independent of auvform.config."""
    d = yaml.safe_load(text)
    n = int(d["followers"])
    tops = []
    for k, t in enumerate(d["topologies"]):
        if "leader" in t:
            leader = tuple(int(i) for i in t["leader"])
        else:
            leader = tuple(i + 1 for i, b in enumerate(t["leader_links"]) if b)
        if "edges" in t:
            edges = tuple((int(i), int(j)) for i, j in t["edges"])
        elif "adjacency" in t:
            A = t["adjacency"]
            edges = tuple((i + 1, j + 1) for i in range(n) for j in range(n) if A[i][j])
        else:
            Lp = t["laplacian"]
            edges = tuple((i + 1, j + 1) for i in range(n) for j in range(n) if i != j and Lp[i][j])
        tops.append(Topo(str(t.get("name", f"topology-{k + 1}")), leader, edges))
    g = d["gains"]
    dwell = (d.get("switching") or {}).get("dwell")
    delay = None
    if d.get("delay") is not None:
        dl = d["delay"]
        delay = (int(dl["min"]), int(dl["max"]), bool(dl.get("varying", True)))
    return Spec(
        name=str(d.get("name", "fleet")),
        n=n,
        topologies=tuple(tops),
        alpha=_dec(g["alpha"]),
        beta=_dec(g["beta"]),
        T=_dec(g["T"]),
        dwell=None if dwell is None else int(dwell),
        delay=delay,
        family=family,
    )


# --------------------------------------------------------------------------- matrices


def _q(x: str | int | Fraction) -> fmpq:
    f = Fraction(x)
    return fmpq(f.numerator, f.denominator)


def m_matrix(n: int, t: Topo) -> list[list[int]]:
    """M = B + L = B + D − A with a_ij = 1 when follower i receives from j (design notes §1)."""
    M = [[0] * n for _ in range(n)]
    for i in t.leader:
        M[i - 1][i - 1] += 1
    for i, j in t.edges:
        M[i - 1][i - 1] += 1
        M[i - 1][j - 1] -= 1
    return M


def unreachable(n: int, t: Topo) -> set[int]:
    """Followers (1-based) with no chain of receive edges back to a follower the leader talks to."""
    informed = set(t.leader)
    changed = True
    while changed:
        changed = False
        for i, j in t.edges:
            if j in informed and i not in informed:
                informed.add(i)
                changed = True
    return set(range(1, n + 1)) - informed


def p_matrix(spec: Spec, t: Topo) -> fmpq_mat:
    """P = [[I, T I], [−αT M, I − βT M]] of (10), exactly."""
    n = spec.n
    a, b, T = _q(spec.alpha), _q(spec.beta), _q(spec.T)
    M = m_matrix(n, t)
    P = fmpq_mat(2 * n, 2 * n)
    for i in range(n):
        P[i, i] = 1
        P[i, n + i] = T
        for j in range(n):
            P[n + i, j] = -a * T * M[i][j]
            P[n + i, n + j] = (1 if i == j else 0) - b * T * M[i][j]
    return P


def phi_matrix(spec: Spec, t: Topo, d: int, d_max: int) -> fmpq_mat:
    """Φ_d of controller (17) on z = [E(k), F(k), E(k−1), F(k−1), …, E(k−d_max), F(k−d_max)]:

    E(k+1) = E(k) + T F(k),
    F(k+1) = F(k) + T[−αK E(k) − βK F(k) + αA E(k−d) + (βA + αdT K) F(k−d)],  K = B + D,

    and a shift register for the history (design notes §3)."""
    n = spec.n
    a, b, T = _q(spec.alpha), _q(spec.beta), _q(spec.T)
    K = [0] * n
    A = [[0] * n for _ in range(n)]
    for i in t.leader:
        K[i - 1] += 1
    for i, j in t.edges:
        K[i - 1] += 1
        A[i - 1][j - 1] = 1
    N = 2 * n * (d_max + 1)
    X = fmpq_mat(N, N)
    c = 2 * n * d  # column of E(k − d)
    for i in range(n):
        X[i, i] = 1
        X[i, n + i] = T
        X[n + i, i] += -a * T * K[i]
        X[n + i, n + i] += 1 - b * T * K[i]
        for j in range(n):
            X[n + i, c + j] += a * T * A[i][j]
            X[n + i, c + n + j] += T * (b * A[i][j] + (a * d * T * K[i] if i == j else 0))
    for blk in range(d_max):
        for r in range(2 * n):
            X[2 * n * (blk + 1) + r, 2 * n * blk + r] = 1
    return X


def to_float(X: fmpq_mat) -> np.ndarray:
    return np.array([[float(v) for v in row] for row in X.tolist()], dtype=float)


# --------------------------------------------------------------------------- exact single modes


def schur_stable(p: fmpq_poly) -> bool:
    """Every root of p strictly inside the unit circle (Schur–Cohn, exact, on the squarefree part).

    With c_N the leading and c_0 the constant coefficient: p is Schur iff |c_0| < |c_N| and the
    degree-(N−1) polynomial (c_N p(z) − c_0 p*(z)) / z is, p*(z) = z^N p(1/z). A root on the unit
    circle makes some step fail the strict inequality. p and its squarefree part have the same
    roots; the recursion runs on the latter so that repeated roots cost nothing.
    """
    if p.degree() < 0:
        return False
    sq = squarefree(p)
    c = [fmpq(x) for x in reversed(sq.coeffs())]  # highest degree first
    while len(c) > 1:
        lead, const = c[0], c[-1]
        if abs(const) >= abs(lead):
            return False
        rev = c[::-1]
        c = [lead * c[i] - const * rev[i] for i in range(len(c) - 1)]
        c = [x / c[0] for x in c]
    return True


def squarefree(p: fmpq_poly) -> fmpq_poly:
    """The product of the distinct irreducible factors of p (same roots, all simple)."""
    _, facs = p.factor_squarefree()
    out = fmpq_poly([1])
    for f, _m in facs:
        out *= f
    return out


def root_moduli(p: fmpq_poly) -> tuple[float, float]:
    """(lower, upper) bounds on max |root| of p from certified isolation (arb balls)."""
    lo, hi = 0.0, 0.0
    _, facs = p.factor_squarefree()
    for f, _m in facs:
        if f.degree() < 1:
            continue
        for r, _k in f.complex_roots():
            a = abs(r)
            lo = max(lo, float(a.lower()))
            hi = max(hi, float(a.upper()))
    return lo, hi


def charpoly_p(spec: Spec, t: Topo) -> fmpq_poly:
    """det(sI − P) for P of (10), exactly.

    Small P: directly (flint's charpoly). Large P: the blocks of sI − P commute, so
    det(sI − P) = det((s−1)² I + T(β(s−1) + αT) M) = (−1)^n Σ_k m_k (−(s−1)²)^k c(s)^(n−k) with
    c(s) = T(β(s−1) + αT) and χ_M(μ) = Σ_k m_k μ^k (tested against the direct form).
    """
    n = spec.n
    if 2 * n <= 40:
        return p_matrix(spec, t).charpoly()
    return charpoly_p_blocks(spec, t)


def charpoly_p_blocks(spec: Spec, t: Topo) -> fmpq_poly:
    n = spec.n
    a, b, T = _q(spec.alpha), _q(spec.beta), _q(spec.T)
    chi = fmpz_mat(m_matrix(n, t)).charpoly().coeffs()
    s1 = fmpq_poly([-1, 1])
    aa = -(s1 * s1)
    c = fmpq_poly([T * (a * T - b), T * b])
    out = fmpq_poly([0])
    for k, mk in enumerate(chi):
        if mk != 0:
            out += fmpq(mk) * aa**k * c ** (n - k)
    return out * (-1) ** n


@dataclass(frozen=True)
class ModeTruth:
    """One fixed mode decided exactly: Schur stable or not, and ρ bracketed by certified roots."""

    label: str
    stable: bool
    rho_lo: float
    rho_hi: float


def mode_truth(spec: Spec, t: Topo, d: int | None) -> ModeTruth:
    """P (``d`` None) or Φ_d on its own lift (same non-zero spectrum as any longer lift)."""
    p = charpoly_p(spec, t) if d is None else phi_matrix(spec, t, d, d).charpoly()
    lo, hi = root_moduli(p)
    label = t.name if d is None else f"{t.name}@{d}"
    return ModeTruth(label, schur_stable(p), lo, hi)


# --------------------------------------------------------------------------- products


@dataclass(frozen=True)
class Letter:
    """One step of a schedule: topology index and delay (None without delay)."""

    topology: int
    delay: int | None


def letters(spec: Spec, delay: int | None = None) -> list[Letter]:
    """Every mode the file allows at one step (``delay`` fixes a constant delay)."""
    k = len(spec.topologies)
    if spec.delay is None:
        return [Letter(j, None) for j in range(k)]
    ds = spec.delays if delay is None else (delay,)
    return [Letter(j, d) for j in range(k) for d in ds]


class Modes:
    """Exact and float matrices of the file's modes, built once, on the lift d_max."""

    def __init__(self, spec: Spec) -> None:
        self.spec = spec
        self._exact: dict[Letter, fmpq_mat] = {}
        self._float: dict[Letter, np.ndarray] = {}

    def exact(self, x: Letter) -> fmpq_mat:
        if x not in self._exact:
            t = self.spec.topologies[x.topology]
            if x.delay is None:
                self._exact[x] = p_matrix(self.spec, t)
            else:
                assert self.spec.delay is not None
                self._exact[x] = phi_matrix(self.spec, t, x.delay, self.spec.delay[1])
        return self._exact[x]

    def float(self, x: Letter) -> np.ndarray:
        if x not in self._float:
            self._float[x] = to_float(self.exact(x))
        return self._float[x]


def runs_of(seq: Sequence[Letter]) -> list[tuple[Letter, int]]:
    out: list[tuple[Letter, int]] = []
    for x in seq:
        if out and out[-1][0] == x:
            out[-1] = (x, out[-1][1] + 1)
        else:
            out.append((x, 1))
    return out


@contextlib.contextmanager
def _prec(bits: int) -> Iterator[None]:
    old = ctx.prec
    ctx.prec = bits
    try:
        yield
    finally:
        ctx.prec = old


def product_rho(modes: Modes, seq: Sequence[Letter]) -> tuple[float, float, str]:
    """(lower, upper, method) bounds on ρ(A_{s_k} ⋯ A_{s_1}), the product in time order.

    ``exact``: the product in rationals, its characteristic polynomial, certified root
    isolation: rigorous. Used whenever N² · k ≤ 10⁵ (it then takes under a second). Otherwise
    ``arb-mid``: the product in 320-bit interval arithmetic, whose midpoint (a rational matrix
    within 2⁻³⁰⁰ relative of the true product) gets the exact treatment: high precision, not a
    proof, and flagged as such in the method.
    """
    N = modes.exact(seq[0]).nrows()
    runs = runs_of(seq)
    if N * N * len(seq) <= 100_000:
        Pi = fmpq_mat(N, N)
        for i in range(N):
            Pi[i, i] = 1
        for x, k in runs:
            Pi = modes.exact(x) ** k * Pi
        lo, hi = root_moduli(Pi.charpoly())
        return lo, hi, "exact"
    with _prec(320):
        Pa = arb_mat(N, N)
        for i in range(N):
            Pa[i, i] = 1
        for x, k in runs:
            Pa = arb_mat(modes.exact(x)) ** k * Pa
        mid = fmpq_mat(N, N)
        for i in range(N):
            for j in range(N):
                mid[i, j] = Pa[i, j].mid().man_exp()[0] * fmpq(2) ** Pa[i, j].mid().man_exp()[1]
    lo, hi = root_moduli(mid.charpoly())
    return lo, hi, "arb-mid"


def growth_bounds(modes: Modes, seq: Sequence[Letter]) -> tuple[float, float]:
    """Proven bounds on ρ(Π)^(1/k): the growth per step of the schedule repeated."""
    lo, hi, _ = product_rho(modes, seq)
    k = len(seq)
    return (lo ** (1.0 / k) if lo > 0 else 0.0), (hi ** (1.0 / k) if math.isfinite(hi) else hi)


# --------------------------------------------------------------------------- witness search


@dataclass(frozen=True)
class Block:
    """A run (or a short run pattern) of one topology: its letters, normalized float product."""

    seq: tuple[Letter, ...]
    mat: np.ndarray
    log: float


def _normalized(X: np.ndarray) -> tuple[np.ndarray, float]:
    s = float(np.max(np.abs(X)))
    if s == 0.0 or not math.isfinite(s):
        return X, 0.0
    return X / s, math.log(s)


def _run_lengths(tau: int, rng: random.Random) -> list[int]:
    """Run lengths τ ≤ t ≤ 2τ − 1 (longer runs split into these): all of them for small τ."""
    if tau <= 20:
        return list(range(tau, 2 * tau))
    base = {tau, tau + 1, tau + 2, tau + 3, tau + 5, 2 * tau - 1, 2 * tau - 2}
    base |= {tau + (tau * k) // 8 for k in range(1, 8)}
    base |= {rng.randrange(tau, 2 * tau) for _ in range(6)}
    return sorted(base)


def _blocks(spec: Spec, modes: Modes, alphabet: list[Letter], rng: random.Random) -> list[Block]:
    """Blocks whose every product respects the file: with dwell τ, runs of one topology of
    τ..2τ−1 samples (adjacent blocks of the same topology merge into a longer run, still ≥ τ)."""
    tau = spec.effective_dwell
    if tau == 1:
        out = []
        for x in alphabet:
            m, lg = _normalized(modes.float(x))
            out.append(Block((x,), m, lg))
        return out
    out = []
    by_top: dict[int, list[Letter]] = {}
    for x in alphabet:
        by_top.setdefault(x.topology, []).append(x)
    for _j, xs in sorted(by_top.items()):
        patterns: list[list[Letter]] = [[x] for x in xs]
        if len(xs) > 1:  # time-varying delay inside a run: alternate extremes
            patterns.append([xs[0], xs[-1]])
            patterns.append([xs[-1], xs[0]])
        for pat in patterns:
            for t in _run_lengths(tau, rng):
                seq = tuple(pat[i % len(pat)] for i in range(t))
                X = np.eye(modes.float(seq[0]).shape[0])
                lg = 0.0
                for x, k in runs_of(seq):
                    X = np.linalg.matrix_power(modes.float(x), k) @ X
                    X, dl = _normalized(X)
                    lg += dl
                out.append(Block(seq, X, lg))
    return out


def _rho_batch(X: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(X), axis=(1, 2))
        r = np.zeros(X.shape[0])
        if ok.any():
            r[ok] = np.max(np.abs(np.linalg.eigvals(X[ok])), axis=-1)
    return r


@dataclass(frozen=True)
class SearchResult:
    """The best file-respecting schedule found, its float growth, and a proven witness if any."""

    best_growth: float  # float estimate of the best ρ(Π)^(1/k) found
    best_seq: tuple[Letter, ...]
    witness: tuple[Letter, ...] | None  # ρ(Π) > 1 proven
    witness_growth: tuple[float, float] | None
    products: int


def search_witness(
    spec: Spec,
    width: int = 48,
    depth: int = 6,
    randoms: int = 150,
    seed: int = 0,
    verify: int = 6,
    modes: Modes | None = None,
) -> SearchResult:
    """Beam search over runs for a schedule the file allows whose growth exceeds one.

    Constant-delay files are searched per delay value (the delay never changes). Each beam level
    extends every kept product by every block (later in time: left multiplication) and keeps the
    ``width`` best by ρ(Π)^(1/k), half of them by ‖Π‖^(1/k) for diversity; ``randoms`` random
    block sequences are tried too. The ``verify`` best candidates with float growth above
    1 − 10⁻⁶ are re-checked rigorously (`growth_bounds`); the first proven above one is returned.
    """
    rng = random.Random(seed)
    modes = modes or Modes(spec)
    groups: list[list[Letter]]
    if spec.delay is not None and spec.constant_delay:
        groups = [letters(spec, d) for d in spec.delays]
    else:
        groups = [letters(spec)]
    cands: dict[tuple[Letter, ...], float] = {}
    count = 0
    for alphabet in groups:
        blocks = _blocks(spec, modes, alphabet, rng)
        N = blocks[0].mat.shape[0]
        W = max(4, min(width, int(3e6 / max(1, len(blocks) * N**3))))
        mats = np.array([b.mat for b in blocks])
        logs = np.array([b.log for b in blocks])
        lens = np.array([len(b.seq) for b in blocks], dtype=float)

        def record(
            seqs: list[tuple[int, ...]], g: np.ndarray, blocks: list[Block] = blocks
        ) -> None:
            for i in np.argsort(-g)[: max(verify, 3)]:
                s = tuple(x for bi in seqs[i] for x in blocks[bi].seq)
                if g[i] > cands.get(s, -1.0):
                    cands[s] = float(g[i])

        # level 1
        bm, bl, bn = mats.copy(), logs.copy(), lens.copy()
        bseq: list[tuple[int, ...]] = [(i,) for i in range(len(blocks))]
        for level in range(depth):
            rho = _rho_batch(bm)
            with np.errstate(divide="ignore"):
                g = np.exp((np.log(np.maximum(rho, 1e-300)) + bl) / bn)
            count += len(bseq)
            record(bseq, g)
            if level == depth - 1:
                break
            nrm = np.linalg.norm(bm, ord=2, axis=(1, 2))
            with np.errstate(divide="ignore"):
                gn = np.exp((np.log(np.maximum(nrm, 1e-300)) + bl) / bn)
            keep = list(np.argsort(-g)[: W // 2 + W % 2])
            for i in np.argsort(-gn):
                if len(keep) >= W:
                    break
                if i not in keep:
                    keep.append(int(i))
            ki = np.array(keep)
            # extend: block acts after the kept product
            new_m = np.einsum("bij,kjl->kbil", mats, bm[ki]).reshape(-1, N, N)
            new_l = (bl[ki][:, None] + logs[None, :]).reshape(-1)
            new_n = (bn[ki][:, None] + lens[None, :]).reshape(-1)
            new_seq = [bseq[k] + (b,) for k in ki for b in range(len(blocks))]
            scale = np.max(np.abs(new_m), axis=(1, 2))
            scale = np.where(scale > 0, scale, 1.0)
            bm = new_m / scale[:, None, None]
            bl = new_l + np.log(scale)
            bn, bseq = new_n, new_seq
        # random block sequences
        for _ in range(randoms):
            k = rng.randint(2, 10)
            idx = tuple(rng.randrange(len(blocks)) for _ in range(k))
            X = np.eye(N)
            lg = 0.0
            for i in idx:
                X = mats[i] @ X
                X, dl = _normalized(X)
                lg += dl + logs[i]
            r = float(_rho_batch(X[None])[0])
            L = float(sum(lens[i] for i in idx))
            gg = math.exp((math.log(max(r, 1e-300)) + lg) / L)
            count += 1
            record([idx], np.array([gg]))
    ranked = sorted(cands.items(), key=lambda kv: -kv[1])
    best_seq, best_g = ranked[0] if ranked else ((), 0.0)
    for s, gf in ranked[:verify]:
        if gf < 1 - 1e-6:
            break
        lo, hi = growth_bounds(modes, s)
        if lo > 1.0:
            return SearchResult(best_g, best_seq, s, (lo, hi), count)
    return SearchResult(best_g, best_seq, None, None, count)


# --------------------------------------------------------------------------- witness checks


def dwell_respected(tops: Sequence[int], tau: int) -> bool:
    """Every run of one topology lasts ≥ τ samples when ``tops`` repeats (runs wrap around)."""
    if tau <= 1 or len(set(tops)) <= 1:
        return True
    k = len(tops)
    start = next(i for i in range(k) if tops[i] != tops[i - 1])  # a switch happens at `start`
    rot = list(tops[start:]) + list(tops[:start])
    return all(r >= tau for _, r in runs_of([Letter(t, None) for t in rot]))


@dataclass(frozen=True)
class WitnessCheck:
    """Whether a rejection's witness replays (proven growth > 1) and respects the file."""

    replays: bool
    respects_file: bool
    reason: str
    growth: tuple[float, float] | None = None
    misreported: bool = False  # the growth/ρ the witness states is off by more than 1e-6


def _seq_letters(spec: Spec, w: Mapping[str, Any]) -> tuple[list[Letter] | None, str]:
    names = [t.name for t in spec.topologies]
    kind = w.get("kind")
    seq = list(w.get("sequence") or [])
    if not seq and kind != "dwell":
        return None, "empty sequence"
    out: list[Letter] = []
    if kind == "switching" and not (seq and isinstance(seq[0], dict)):
        if spec.delay is not None:
            return None, "a topology-only witness for a file with delay"
        for s in seq:
            if s not in names:
                return None, f"topology {s!r} is not in the file"
            out.append(Letter(names.index(s), None))
    elif kind == "delay":
        if spec.delay is None:
            return None, "a delay witness for a file without delay"
        top = w.get("topology", names[0] if len(names) == 1 else None)
        if top not in names:
            return None, f"topology {top!r} is not in the file"
        out = [Letter(names.index(top), int(d)) for d in seq]
    elif kind == "dwell":  # runs: [{topology, delay, samples}]
        for r in w.get("runs") or []:
            if r.get("topology") not in names:
                return None, f"topology {r.get('topology')!r} is not in the file"
            d = r.get("delay")
            if (d is None) != (spec.delay is None):
                return None, "delay given for a file without delay, or missing"
            out += [Letter(names.index(r["topology"]), None if d is None else int(d))] * int(
                r["samples"]
            )
        if not out:
            return None, "empty sequence"
    elif kind == "switching-delay" or (kind == "switching" and seq and isinstance(seq[0], dict)):
        if spec.delay is None:
            return None, "a delay witness for a file without delay"
        for s in seq:
            if s.get("topology") not in names:
                return None, f"topology {s.get('topology')!r} is not in the file"
            out.append(Letter(names.index(s["topology"]), int(s["delay"])))
    else:
        return None, f"unknown witness kind {kind!r}"
    return out, ""


def check_witness(
    spec: Spec, w: Mapping[str, Any] | None, modes: Modes | None = None
) -> WitnessCheck:
    """Replay a rejection's witness in exact arithmetic and check it against the file."""
    if w is None:
        return WitnessCheck(False, False, "rejected without a witness")
    modes = modes or Modes(spec)
    names = [t.name for t in spec.topologies]
    kind = w.get("kind")
    if kind == "unreachable":
        if w.get("topology") not in names:
            return WitnessCheck(False, False, f"topology {w.get('topology')!r} is not in the file")
        t = spec.topologies[names.index(w["topology"])]
        bad = unreachable(spec.n, t)
        claimed = set(int(i) for i in w.get("followers", []))
        ok = bool(claimed) and claimed <= bad
        return WitnessCheck(
            ok, True, "" if ok else f"followers {sorted(claimed)} can reach the leader"
        )
    if kind == "eigenvalue":
        if w.get("topology") not in names:
            return WitnessCheck(False, False, f"topology {w.get('topology')!r} is not in the file")
        if spec.delay is not None:
            return WitnessCheck(False, False, "an undelayed-mode witness for a file with delay")
        mt = mode_truth(spec, spec.topologies[names.index(w["topology"])], None)
        mis = "rho" in w and abs(float(w["rho"]) - (mt.rho_lo + mt.rho_hi) / 2) > 1e-6
        if mt.stable:
            return WitnessCheck(
                False,
                True,
                f"topology {w['topology']} is Schur stable in exact arithmetic "
                f"(ρ = {mt.rho_hi:.9f}, witness says {w.get('rho')})",
                (mt.rho_lo, mt.rho_hi),
                mis,
            )
        return WitnessCheck(True, True, "", (mt.rho_lo, mt.rho_hi), mis)
    seq, why = _seq_letters(spec, w)
    if seq is None:
        return WitnessCheck(False, False, why)
    assert spec.delay is not None or all(x.delay is None for x in seq)
    respects, reasons = True, []
    if spec.delay is not None:
        lo, hi, _ = spec.delay
        if any(not lo <= (x.delay or 0) <= hi for x in seq):
            respects = False
            reasons.append(f"a delay outside [{lo}, {hi}]")
        if spec.constant_delay and len({x.delay for x in seq}) > 1:
            respects = False
            reasons.append("several delay values in a constant-delay file")
    tau = spec.effective_dwell
    tops = [x.topology for x in seq]
    if not dwell_respected(tops, tau):
        respects = False
        rl = [r for _, r in runs_of([Letter(t, None) for t in tops])]
        reasons.append(f"topology runs {rl[:8]} (cyclic) shorter than the dwell {tau}")
    if spec.delay is not None and len(seq) == 1 and (len(names) == 1 or kind == "delay"):
        mt = mode_truth(spec, spec.topologies[seq[0].topology], seq[0].delay)
        glo, ghi = mt.rho_lo, mt.rho_hi
        replays = not mt.stable
    else:
        glo, ghi = growth_bounds(modes, seq)
        replays = glo > 1.0
    stated = w.get("growth", w.get("rho"))
    mis = stated is not None and math.isfinite(ghi) and abs(float(stated) - (glo + ghi) / 2) > 1e-6
    if not replays:
        reasons.insert(0, f"does not grow: ρ(Π)^(1/k) ≤ {ghi:.9f}")
    return WitnessCheck(replays, respects, "; ".join(reasons), (glo, ghi), mis)


# --------------------------------------------------------------------------- certificates


def exact_positive_definite(X: fmpq_mat) -> bool:
    """Symmetric X ≻ 0, decided exactly: Gaussian elimination, every pivot > 0 (Sylvester)."""
    n = X.nrows()
    A = [[X[i, j] for j in range(n)] for i in range(n)]
    for k in range(n):
        if A[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            f = A[i][k] / A[k][k]
            if f != 0:
                for j in range(k, n):
                    A[i][j] -= f * A[k][j]
    return True


def _rational(M: np.ndarray) -> fmpq_mat:
    n, m = M.shape
    out = fmpq_mat(n, m)
    for i in range(n):
        for j in range(m):
            f = Fraction(float(M[i, j]))
            out[i, j] = fmpq(f.numerator, f.denominator)
    return out


def _certificates(result: Any) -> list[tuple[np.ndarray, tuple[np.ndarray, ...]]]:
    """(P, matrices) of every quadratic certificate a CertifyResult exposes (either API)."""
    out = []
    for c in getattr(result, "certificates", ()) or ():
        if isinstance(c, tuple) and len(c) == 3:  # (label, QuadraticCertificate, matrices)
            q, mats = c[1], c[2]
        else:
            q, mats = getattr(c, "quadratic", None), getattr(c, "matrices", ())
        P = getattr(q, "P", None)
        if P is not None and mats:
            out.append((np.asarray(P, dtype=float), tuple(np.asarray(A) for A in mats)))
    return out


def check_certificates(spec: Spec, result: Any) -> list[Finding]:
    """Re-verify, in exact arithmetic on the oracle's own P of (10), each quadratic certificate
    of an undelayed fleet: P ≻ 0 and P − AᵀPA ≻ 0 for every mode A it covers (so ‖A‖_P < 1).
    A certificate whose matrices are not the file's P (e.g. a reduced delay lift) is skipped."""
    if spec.delay is not None or spec.n > 8:
        return []
    modes = Modes(spec)
    mine = [(modes.float(x), modes.exact(x)) for x in letters(spec)]
    out = []
    for P, mats in _certificates(result):
        if P.shape != (2 * spec.n, 2 * spec.n):
            continue
        exact_modes = []
        for A in mats:
            hit = [E for F, E in mine if F.shape == A.shape and np.allclose(F, A, atol=1e-12)]
            if not hit:
                break
            exact_modes.append(hit[0])
        else:
            Pq = _rational((P + P.T) / 2)
            if not exact_positive_definite(Pq):
                out.append(Finding("unproven-certificate", "P is not positive definite (exact)"))
                continue
            for A in exact_modes:
                if not exact_positive_definite(Pq - A.transpose() * Pq * A):
                    out.append(
                        Finding(
                            "unproven-certificate",
                            "P − AᵀPA is not positive definite in exact arithmetic: the "
                            "certificate does not prove ‖A‖_P < 1",
                        )
                    )
                    break
    return out


# --------------------------------------------------------------------------- truth and judgement


@dataclass(frozen=True)
class Truth:
    """What the oracle knows about a fleet: every single mode decided exactly, and the best
    file-respecting schedule its search found (a lower bound only)."""

    modes: tuple[ModeTruth, ...]
    search: SearchResult | None

    @property
    def modes_stable(self) -> bool:
        return all(m.stable for m in self.modes)

    @property
    def rho_hi(self) -> float:
        return max(m.rho_hi for m in self.modes)

    @property
    def rho_lo(self) -> float:
        return max(m.rho_lo for m in self.modes)


def single_modes(spec: Spec) -> tuple[ModeTruth, ...]:
    """Every topology (and delay) held forever: each must be Schur for the fleet to be stable."""
    ds: Sequence[int | None] = spec.delays or (None,)
    return tuple(mode_truth(spec, t, d) for t in spec.topologies for d in ds)


def truth(spec: Spec, search: bool = True, **search_kw: Any) -> Truth:
    modes = single_modes(spec)
    res = None
    if search and not spec.exactly_decidable and all(m.stable for m in modes):
        res = search_witness(spec, **search_kw)
    return Truth(modes, res)


KINDS = (
    "false-certificate",
    "unproven-certificate",
    "false-rejection",
    "witness-breaks-file",
    "exact-undecided",
)
"""Soundness failures (each makes a verdict wrong)."""
NOTES = ("missed-witness", "misreported-growth", "error")
"""Not wrong, but counted: a witness the oracle found and auvform did not (inconclusive),
a witness whose stated growth is off by more than 1e-6, and internal errors."""

MARGIN = 1e-8
"""An exactly decidable mode with |ρ − 1| above this must be decided (not inconclusive)."""


@dataclass(frozen=True)
class Finding:
    kind: str
    detail: str


def judge(
    spec: Spec, verdict: str, witness: Mapping[str, Any] | None, message: str = "", **search_kw: Any
) -> tuple[list[Finding], Truth]:
    """Everything wrong with one verdict, judged against the oracle."""
    out: list[Finding] = []
    if verdict == "invalid":
        return [Finding("error", f"auvform calls a valid file invalid: {message}")], Truth((), None)
    need_search = verdict in ("certified", "inconclusive")
    tr = truth(spec, search=need_search, **search_kw)
    if "internal error" in message:
        out.append(Finding("error", message))
    if verdict == "certified":
        if not tr.modes_stable:
            bad = [m.label for m in tr.modes if not m.stable]
            out.append(Finding("false-certificate", f"modes {bad} are not Schur (exact)"))
        elif tr.search is not None and tr.search.witness is not None:
            s = tr.search
            assert s.witness_growth is not None
            out.append(
                Finding(
                    "false-certificate",
                    f"the schedule {describe(spec, s.witness)} (allowed by the file) grows "
                    f"×{s.witness_growth[0]:.6f} per step (proven)",
                )
            )
    elif verdict == "rejected":
        wc = check_witness(spec, witness)
        if not wc.replays:
            out.append(Finding("false-rejection", f"witness {_short(witness)}: {wc.reason}"))
        elif not wc.respects_file:
            out.append(Finding("witness-breaks-file", f"witness {_short(witness)}: {wc.reason}"))
        if wc.misreported and wc.replays:
            out.append(
                Finding(
                    "misreported-growth",
                    f"witness states {_stated(witness)}, true {wc.growth}",
                )
            )
    elif verdict == "inconclusive":
        if tr.search is not None and tr.search.witness is not None:
            assert tr.search.witness_growth is not None
            out.append(
                Finding(
                    "missed-witness",
                    f"{describe(spec, tr.search.witness)} grows ×{tr.search.witness_growth[0]:.6f}",
                )
            )
        elif not tr.modes_stable and not spec.exactly_decidable:
            bad = [m.label for m in tr.modes if not m.stable]
            out.append(Finding("missed-witness", f"mode(s) {bad} are unstable alone (exact)"))
    if spec.exactly_decidable and verdict == "inconclusive":
        if tr.rho_lo > 1 + MARGIN or (tr.modes_stable and tr.rho_hi < 1 - MARGIN):
            out.append(
                Finding(
                    "exact-undecided",
                    f"an exactly decidable fleet (ρ ∈ [{tr.rho_lo:.9f}, {tr.rho_hi:.9f}], "
                    f"{'stable' if tr.modes_stable else 'unstable'}) left inconclusive: {message}",
                )
            )
    return out, tr


def judge_dwell_claim(spec: Spec, dwell: int, **search_kw: Any) -> list[Finding]:
    """auvform's "smallest certified dwell: τ" is a certificate too: search at dwell τ."""
    if spec.dwell == dwell and spec.delay is None:
        return []  # the same search as the verdict's own check
    s = dataclasses.replace(
        spec, dwell=dwell, delay=None if spec.delay == (0, 0, True) else spec.delay
    )
    if s.delay is not None:
        return []  # auvform only certifies dwell times of undelayed topology switching
    r = search_witness(s, **search_kw)
    if r.witness is None:
        return []
    assert r.witness_growth is not None
    return [
        Finding(
            "false-certificate",
            f"'smallest certified dwell: {dwell}', yet {describe(s, r.witness)} (every run ≥ "
            f"{dwell}) grows ×{r.witness_growth[0]:.6f} per step (proven)",
        )
    ]


def _stated(w: Mapping[str, Any] | None) -> Any:
    return None if w is None else w.get("growth", w.get("rho"))


def _short(w: Mapping[str, Any] | None) -> str:
    if w is None:
        return "None"
    d = {k: v for k, v in w.items() if k not in ("replayed_growth",)}
    s = str(d)
    return s if len(s) < 160 else s[:157] + "…"


def describe(spec: Spec, seq: Sequence[Letter]) -> str:
    """Runs of a schedule: ``name×samples`` (``name@delay×samples`` with delay)."""
    parts = []
    for x, k in runs_of(seq):
        nm = spec.topologies[x.topology].name + ("" if x.delay is None else f"@{x.delay}")
        parts.append(f"{nm}×{k}")
    return ", ".join(parts)


# --------------------------------------------------------------------------- generator


def _float_mode(
    n: int, t: Topo, d: int | None, d_max: int, a: float, b: float, T: float
) -> np.ndarray:
    """P of (10) or Φ_d of (17) in floating point, for the generator's gain calibration only."""
    K = np.zeros(n)
    A = np.zeros((n, n))
    for i in t.leader:
        K[i - 1] += 1
    for i, j in t.edges:
        K[i - 1] += 1
        A[i - 1, j - 1] = 1
    I = np.eye(n)
    if d is None:
        M = np.diag(K) - A
        return np.block([[I, T * I], [-a * T * M, I - b * T * M]])
    N = 2 * n * (d_max + 1)
    X = np.zeros((N, N))
    X[:n, :n] = I
    X[:n, n : 2 * n] = T * I
    X[n : 2 * n, :n] += -a * T * np.diag(K)
    X[n : 2 * n, n : 2 * n] += I - b * T * np.diag(K)
    c = 2 * n * d
    X[n : 2 * n, c : c + n] += a * T * A
    X[n : 2 * n, c + n : c + 2 * n] += T * (b * A + a * d * T * np.diag(K))
    for blk in range(d_max):
        X[2 * n * (blk + 1) : 2 * n * (blk + 2), 2 * n * blk : 2 * n * (blk + 1)] = np.eye(2 * n)
    return X


def _max_rho(spec: Spec, alpha: float, beta: float, T: float) -> float:
    ds: Sequence[int | None] = spec.delays or (None,)
    return max(
        float(
            np.max(
                np.abs(np.linalg.eigvals(_float_mode(spec.n, t, d, d if d else 0, alpha, beta, T)))
            )
        )
        for t in spec.topologies
        for d in ds
    )


def _sig(x: float, digits: int = 5) -> str:
    return f"{x:.{digits}g}" if "e" not in f"{x:.{digits}g}" else f"{x:.{digits + 4}f}"


def near_boundary_gains(
    spec: Spec, rng: random.Random, lo: float = 0.95, hi: float = 1.02
) -> tuple[str, str, str]:
    """Gains whose largest per-mode ρ lies in [lo, hi]: a random ratio β/α and period T, then
    a scan and bisection over the scale of (α, β). Falls back to the closest value found."""
    best: tuple[float, tuple[str, str, str]] | None = None
    for _ in range(6):
        T = math.exp(rng.uniform(math.log(0.05), math.log(1.0)))
        r = math.exp(rng.uniform(math.log(0.3), math.log(12.0)))
        target = rng.uniform(lo, hi)
        grid = np.exp(np.linspace(math.log(1e-4), math.log(8.0), 24)) / (T * T)
        vals = [_max_rho(spec, float(a), r * a * T, T) for a in grid]
        for i in range(len(grid) - 1):
            f0, f1 = vals[i] - target, vals[i + 1] - target
            if f0 * f1 <= 0:
                a0, a1 = float(grid[i]), float(grid[i + 1])
                for _k in range(30):
                    am = math.sqrt(a0 * a1)
                    fm = _max_rho(spec, am, r * am * T, T) - target
                    if fm * f0 <= 0:
                        a1 = am
                    else:
                        a0, f0 = am, fm
                a = math.sqrt(a0 * a1)
                return _sig(a), _sig(r * a * T), _sig(T)
        for a, v in zip(grid, vals):
            dist = min(abs(v - lo), abs(v - hi)) if not lo <= v <= hi else 0.0
            if best is None or dist < best[0]:
                best = (dist, (_sig(a), _sig(r * a * T), _sig(T)))
    assert best is not None
    return best[1]


def random_topology(n: int, name: str, rng: random.Random, reachable: bool = True) -> Topo:
    for _ in range(50):
        k = rng.randint(1, n)
        leader = tuple(sorted(rng.sample(range(1, n + 1), k)))
        p = rng.uniform(0.15, 0.7)
        undirected = rng.random() < 0.3
        edges: set[tuple[int, int]] = set()
        for i in range(1, n + 1):
            for j in range(1, n + 1):
                if i < j and rng.random() < p:
                    if undirected:
                        edges |= {(i, j), (j, i)}
                    else:
                        edges.add((i, j) if rng.random() < 0.5 else (j, i))
                        if rng.random() < 0.3:
                            edges.add((j, i))
        t = Topo(name, leader, tuple(sorted(edges)))
        if not reachable or not unreachable(n, t):
            return t
    return Topo(name, tuple(range(1, n + 1)), ())


def chain(n: int, name: str = "chain") -> Topo:
    """The directed chain: the leader talks to follower 1, follower i receives from i − 1.
    M is lower bidiagonal with a single eigenvalue 1 in one n×n Jordan block."""
    return Topo(name, (1,), tuple((i, i - 1) for i in range(2, n + 1)))


RING_STAR = (Topo("ring", (1,), ((1, 2), (2, 1))), Topo("star", (1, 2), ((2, 1),)))
"""The two topologies of design notes §4 (per-mode stable, switching unstable)."""
PAIR_GAINS = ("0.67084", "0.81483", "0.69590")
EX2 = Topo("degraded", (1,), ((1, 2), (2, 1), (3, 1), (4, 3)))

# ρ of the chain with β = T = 1 is √α: these give 0.995, 0.99, 0.999, 1 − 10⁻⁶, 1.001, 1.01
CHAIN_ALPHAS = ("0.990025", "0.9801", "0.998001", "0.999998000001", "1.002001", "1.0201")
CHAIN_LENGTHS = (2, 3, 4, 5, 6, 8, 12, 16, 24, 32, 48, 64, 128)


def family_chain(rng: random.Random, i: int, max_n: int = 128) -> Spec:
    ns = [n for n in CHAIN_LENGTHS if n <= max_n]
    n = ns[i % len(ns)] if i >= 0 else rng.choice(ns)
    if rng.random() < 0.7:
        a, b, T = rng.choice(CHAIN_ALPHAS), "1", "1"
    else:
        s = Spec("c", n, (chain(n),), "1", "1", "1")
        a, b, T = near_boundary_gains(s, rng, 0.97, 1.01)
    delay = None
    if n <= 4 and rng.random() < 0.3:
        d = rng.randint(0, 2)
        delay = (d, d + rng.randint(0, 1), rng.random() < 0.3)
        if delay[2] and delay[0] != delay[1]:
            delay = (delay[0], delay[1], False)
    return Spec(f"chain-{n}-{i}", n, (chain(n),), a, b, T, delay=delay, family="chain")


def family_pair(rng: random.Random, i: int) -> Spec:
    dwell = rng.choice([None, 2, 3, 4, 5, 6, 7, 8, 10, 13, 20, 40, 100, 932])
    delay = (0, 0, True) if rng.random() < 0.3 else None
    a, b, T = PAIR_GAINS
    if rng.random() < 0.5:
        s = Spec("p", 2, RING_STAR, a, b, T)
        a, b, T = near_boundary_gains(s, rng, 0.85, 0.999)
    return Spec(f"pair-{i}", 2, RING_STAR, a, b, T, dwell=dwell, delay=delay, family="pair")


DWELLS = (2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25, 32, 40)


def dwell_near_threshold(spec: Spec, rng: random.Random, hi: int = 64) -> int | None:
    """A dwell time at the edge of what the fleet tolerates.

    Bisection for τ*, the largest dwell in [1, ``hi``] at which a quick oracle search still finds
    a growing schedule (assuming, as is typical, that longer dwells are safer); then τ* minus 0–6
    (the truth is "unstable", barely: a false certificate there is caught) or, 30 % of the time,
    τ* plus 1–3 (probably stable, barely). None when even arbitrary switching looks stable.
    """

    def grows(tau: int) -> bool:
        r = search_witness(
            dataclasses.replace(spec, dwell=tau),
            width=16,
            depth=4,
            randoms=30,
            seed=rng.randrange(1 << 30),
            verify=0,
        )
        return r.best_growth > 1.0

    if not grows(1):
        return None
    lo, up = 1, hi + 1  # grows(lo), assume not grows(up)
    while up - lo > 1:
        mid = (lo + up) // 2
        if grows(mid):
            lo = mid
        else:
            up = mid
    if rng.random() < 0.3:
        return lo + rng.randint(1, 3)
    return max(2, lo - rng.choice([0, 0, 1, 2, 3, 4, 5, 6]))


def family_dwell3(rng: random.Random, i: int, edge: bool = True) -> Spec:
    """Two followers, three topologies, a dwell time: where the dwell check was unsound.

    With ``edge``, 80 % get a dwell at the edge of what the fleet tolerates
    (`dwell_near_threshold`, a few quick searches each); otherwise the dwell is drawn."""
    for _ in range(8 if edge else 1):  # prefer fleets whose arbitrary switching diverges
        tops = tuple(random_topology(2, f"t{k + 1}", rng) for k in range(3))
        s = Spec("d", 2, tops, "1", "1", "1")
        a, b, T = (
            near_boundary_gains(s, rng, 0.97, 0.998)
            if edge
            else near_boundary_gains(s, rng, 0.96, 0.995)
        )
        s = dataclasses.replace(s, alpha=a, beta=b, T=T)
        r = search_witness(s, width=16, depth=4, randoms=30, seed=rng.randrange(1 << 30), verify=0)
        if r.best_growth > 1.0:
            break
    dwell = None
    if edge and rng.random() < 0.8:
        dwell = dwell_near_threshold(s, rng)
    if dwell is None:
        dwell = rng.choice(DWELLS)
    delay = (0, 0, True) if rng.random() < 0.15 else None
    return Spec(f"dwell3-{i}", 2, tops, a, b, T, dwell=dwell, delay=delay, family="dwell3")


def family_theorem2(rng: random.Random, i: int) -> Spec:
    """Design notes §3: Theorem 2 holds, yet constant delays 3 and 4 diverge."""
    lo = rng.choice([1, 2, 3])
    hi = rng.choice([h for h in (3, 4) if h >= lo])
    varying = rng.random() < 0.5
    if rng.random() < 0.3:
        lo = hi = rng.choice([1, 2, 3, 4])
    return Spec(
        f"theorem2-{i}",
        4,
        (EX2,),
        "0.1728",
        "1.4487",
        "0.5",
        delay=(lo, hi, varying),
        family="theorem2",
    )


def family_random(rng: random.Random, i: int) -> Spec:
    n = rng.choices([1, 2, 3, 4, 5, 6], weights=[10, 30, 25, 20, 8, 7])[0]
    k = rng.choices([1, 2, 3], weights=[40, 40, 20])[0]
    tops = tuple(
        random_topology(n, f"t{j + 1}", rng, reachable=rng.random() < 0.95) for j in range(k)
    )
    dwell = rng.choice([2, 3, 5, 8, 13, 20, 40]) if k > 1 and rng.random() < 0.4 else None
    delay = None
    if rng.random() < 0.3:
        dmin = rng.choice([0, 0, 1, 2])
        dmax = dmin + rng.choice([0, 1, 1, 2, 3])
        while 2 * n * (dmax + 1) > 40 and dmax > dmin:
            dmax -= 1
        if 2 * n * (dmax + 1) <= 40:
            delay = (dmin, dmax, rng.random() < 0.6)
    s = Spec("r", n, tops, "1", "1", "1", dwell=dwell, delay=delay)
    a, b, T = near_boundary_gains(s, rng)
    return Spec(f"random-{i}", n, tops, a, b, T, dwell=dwell, delay=delay, family="random")


FAMILIES = {
    "random": (family_random, 50),
    "dwell3": (family_dwell3, 25),
    "chain": (family_chain, 10),
    "pair": (family_pair, 10),
    "theorem2": (family_theorem2, 5),
}


def plan(count: int, seed: int = 0) -> list[tuple[str, int, int]]:
    """(family, sub-seed, index) of each fleet `generate` makes: cheap, so that the fleets
    themselves can be built in parallel (`build`) and still be the same."""
    rng = random.Random(seed)
    names = list(FAMILIES)
    weights = [FAMILIES[k][1] for k in names]
    out = []
    for i in range(count):
        fam = rng.choices(names, weights=weights)[0]
        out.append((fam, rng.getrandbits(64), i))
    return out


def build(
    item: tuple[str, int, int], seed: int = 0, max_chain: int = 128, edge_dwell: bool = True
) -> Spec:
    """The fleet of one `plan` entry."""
    fam, sub_seed, i = item
    sub = random.Random(sub_seed)
    if fam == "chain":
        s = family_chain(sub, -1, max_chain)
    elif fam == "dwell3":
        s = family_dwell3(sub, i, edge_dwell)
    else:
        s = FAMILIES[fam][0](sub, i)
    return dataclasses.replace(s, name=f"{s.family}-{seed}-{i}")


def generate(
    count: int, seed: int = 0, max_chain: int = 128, edge_dwell: bool = True
) -> list[Spec]:
    """``count`` adversarial fleets, deterministic in ``seed`` (families weighted by FAMILIES).

    ``edge_dwell`` False skips the dwell-threshold searches of `family_dwell3` (fast, for CI)."""
    return [build(it, seed, max_chain, edge_dwell) for it in plan(count, seed)]


# --------------------------------------------------------------------------- the system under test


def _api() -> tuple[Any, Any]:
    """(certify, CertifyOptions) of the installed auvform: ``auvform.certify`` (up to 0.1) or
    ``auvform.certification`` (its successor)."""
    try:
        from auvform.certification import CertifyOptions, certify
    except ImportError:
        from auvform.certify import CertifyOptions, certify  # type: ignore[no-redef]
    return certify, CertifyOptions


def witness_json(w: Any) -> Mapping[str, Any] | None:
    """The witness as the JSON mapping of the report (typed witnesses are converted)."""
    if w is None or isinstance(w, Mapping):
        return w
    from auvform.report.evidence import witness_to_dict

    return witness_to_dict(w)


def certify_options(**overrides: Any) -> Any:
    """auvform's CertifyOptions without simulation; ``overrides`` that the installed version
    does not know (e.g. a renamed budget) are dropped, so the harness survives option renames."""
    _, CertifyOptions = _api()

    known = {f.name for f in dataclasses.fields(CertifyOptions)}
    kw = {k: v for k, v in overrides.items() if k in known}
    kw["simulate"] = False
    return CertifyOptions(**kw)


@dataclass(frozen=True)
class Outcome:
    """auvform's verdict on one fleet and the oracle's findings."""

    spec: Spec
    verdict: str
    witness: Mapping[str, Any] | None
    message: str
    findings: tuple[Finding, ...] = field(default_factory=tuple)
    seconds: float = 0.0
    oracle_seconds: float = 0.0


@dataclass(frozen=True)
class Verdict:
    """What auvform said: verdict, witness, message, and the dwell it claims to certify."""

    verdict: str
    witness: Mapping[str, Any] | None
    message: str
    smallest_dwell: int | None = None  # "smallest certified dwell" of the dwell check, if any
    result: Any = None  # the CertifyResult itself


def _claimed_dwell(result: Any) -> int | None:
    for c in getattr(result, "checks", ()):
        if getattr(c, "name", None) == "dwell":
            v = dict(getattr(c, "data", {}) or {}).get("smallest_certified_dwell")
            return int(v) if isinstance(v, (int, float)) and v else None
    return None


def run_auvform(spec: Spec, **options: Any) -> Verdict:
    """Load the fleet's YAML with auvform and certify it (no simulation)."""
    from auvform.config import loads

    certify, _ = _api()
    try:
        fleet = loads(spec.to_yaml(), f"{spec.name}.yaml")
        r = certify(fleet, certify_options(**options))
        w = witness_json(r.witness)
    except Exception as exc:  # the harness reports, it does not crash
        return Verdict("inconclusive", None, f"internal error: {type(exc).__name__}: {exc}")
    return Verdict(str(r.verdict), w, r.message, _claimed_dwell(r), r)


def examine(spec: Spec, options: Mapping[str, Any] | None = None, **search_kw: Any) -> Outcome:
    """Run auvform on a fleet and judge the verdict."""
    import time

    t0 = time.perf_counter()
    v = run_auvform(spec, **(options or {}))
    t1 = time.perf_counter()
    findings, _ = judge(spec, v.verdict, v.witness, v.message, **search_kw)
    if v.smallest_dwell is not None and len(spec.topologies) > 1:
        findings += judge_dwell_claim(spec, v.smallest_dwell, **search_kw)
    if v.verdict == "certified" and v.result is not None:
        findings += check_certificates(spec, v.result)
    t2 = time.perf_counter()
    return Outcome(spec, v.verdict, v.witness, v.message, tuple(findings), t1 - t0, t2 - t1)
