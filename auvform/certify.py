"""The verdict: certified (a sound certificate), rejected (a replayable witness) or inconclusive.

The paper's Theorems 1 and 2 are always evaluated and reported as the paper's, beside the
exact checks that decide the verdict:

* fixed topology, no delay: ρ(P) of (10), with a verified Lyapunov function (Theorem 1 is exact
  here, and auvform checks that it agrees);
* alterable topology: the switched system over the P of every topology (`auvform.switching`);
* delay: the exact lifted loop Φ_d of controller (17) for every d (design notes §3), as a
  switched system when the delay varies. Theorem 2 (≡ ρ(S) < 1 of (18)) is never evidence.

A result within ``tol`` of ρ = 1 is never certified.

Example
-------
>>> from auvform.config import loads
>>> fleet = loads('''
... version: 1
... followers: 4
... topologies:
...   - leader: [1]
...     edges: [[1, 2], [2, 1], [3, 1], [4, 3]]
... gains: {alpha: 0.25, beta: 0.92, T: 0.2}
... ''', "ex2.yaml")
>>> result = certify(fleet, CertifyOptions(simulate=False))
>>> result.verdict, round(result.rate, 6)
('certified', 0.966198)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvform.config import ConfigError, FleetConfig, Gains
from auvform.exact import exact_mode_stable
from auvform.spectra import (
    closed_loop_matrix,
    lifted_delay_matrix,
    paper_delay_matrix,
    quadratic_root_moduli,
    reduced_delay_matrix,
    schur_cohn_stable,
    settling_samples,
    spectral_radius,
)
from auvform.switching import (
    QuadraticCertificate,
    SwitchingAnalysis,
    analyze_switching,
    dwell_time_bound,
    lyapunov_certificate,
)
from auvform.theorems import failed_inequalities, theorem1, theorem2
from auvform.topology import Topology, eigenvalues, unreachable_followers

__all__ = ["CertifyOptions", "CertifyResult", "Check", "Mode", "certify", "invalid_result"]

VERDICTS = ("certified", "rejected", "inconclusive", "invalid")


@dataclass(frozen=True)
class CertifyOptions:
    """How hard to try, and how strict to be."""

    tol: float = 1e-9
    search_depth: int = 8
    time_budget: float = 20.0
    simulate: bool = True
    simulation_steps: int | None = None
    seed: int = 0
    quick: bool = False  # one permissive SDP question per mode set (screening in sweeps)


@dataclass(frozen=True)
class Check:
    """One check: its name, whether it holds, a one-line summary and JSON-able details."""

    name: str
    holds: bool | None
    summary: str
    data: Mapping[str, Any] = field(default_factory=dict)
    paper: bool = False


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode of the closed loop: which topology and delay, and its matrices."""

    topology: Topology
    delay: int | None
    matrix: np.ndarray  # matrix used for analysis (P, or the reduced lift)
    full: np.ndarray  # P, or the full lift Φ_d, used to replay witnesses

    @property
    def label(self) -> Any:
        if self.delay is None:
            return self.topology.name
        return {"topology": self.topology.name, "delay": self.delay}


@dataclass(frozen=True, eq=False)
class CertifyResult:
    """The verdict for one fleet file, with every check and the evidence."""

    file: str
    name: str
    verdict: str
    checks: tuple[Check, ...]
    witness: Mapping[str, Any] | None
    message: str
    line: int | None = None
    key: str | None = None
    rate: float | None = None  # proven (or, for one mode, exact) contraction per sample
    T: float | None = None
    certificates: tuple[tuple[str, QuadraticCertificate, tuple[np.ndarray, ...]], ...] = ()

    @property
    def settling_samples(self) -> float | None:
        return None if self.rate is None else settling_samples(self.rate)

    @property
    def settling_seconds(self) -> float | None:
        s = self.settling_samples
        return None if s is None or self.T is None else s * self.T

    def check(self, name: str) -> Check | None:
        return next((c for c in self.checks if c.name == name), None)

    @property
    def exit_code(self) -> int:
        return {"certified": 0, "invalid": 2}.get(self.verdict, 1)


def invalid_result(error: ConfigError) -> CertifyResult:
    """The result for a file that could not be loaded."""
    return CertifyResult(
        file=error.file,
        name="",
        verdict="invalid",
        checks=(),
        witness=None,
        message=str(error),
        line=error.line,
        key=error.key or None,
    )


def internal_error_result(file: str, exc: BaseException) -> CertifyResult:
    """The result for a file on which auvform itself failed: inconclusive, never certified."""
    return CertifyResult(
        file=file,
        name="",
        verdict="inconclusive",
        checks=(),
        witness=None,
        message=f"internal error (please report): {type(exc).__name__}: {' '.join(str(exc).split())}",
    )


def _complete_gains(fleet: FleetConfig) -> Gains:
    g = fleet.gains
    for k in ("alpha", "beta", "T"):
        if getattr(g, k) is None:
            raise ConfigError(
                fleet.path,
                fleet.line_of(f"gains.{k}") or fleet.line_of("gains") or 1,
                f"gains.{k}",
                f"missing (give it in the file or with --{k})",
            )
    return g


def _lam(z: complex) -> list[float]:
    return [round(float(z.real), 12), round(float(z.imag), 12)]


def _fmt_seq(seq: Sequence[Any], limit: int = 8) -> str:
    parts = [str(s) if not isinstance(s, dict) else f"{s['topology']}@{s['delay']}" for s in seq]
    text = ", ".join(parts[:limit])
    return text + (", …" if len(parts) > limit else "")


def _theorem_check(fleet: FleetConfig, g: Gains, tol: float) -> tuple[Check, Check]:
    """The paper's theorem (1 or 2) and the spectral check of its own model (P or S)."""
    delays = fleet.delay.values if fleet.delay else (None,)
    per: list[dict[str, Any]] = []
    spectral: list[dict[str, Any]] = []
    all_hold, worst_rho, agrees, sc_agrees = True, 0.0, True, True
    for top in fleet.topologies:
        lam = eigenvalues(top)
        for d in delays:
            if d is None:
                th = theorem1(lam, g.alpha, g.beta, g.T)
                X = closed_loop_matrix(top.M, g.alpha, g.beta, g.T)
                a_eff = g.alpha
            else:
                th = theorem2(lam, g.alpha, g.beta, g.T, d)
                X = paper_delay_matrix(top.M, g.alpha, g.beta, g.T, d)
                a_eff = g.alpha * (d + 1)
            holds = bool(th.holds)
            all_hold &= holds
            fails = failed_inequalities(th)
            entry: dict[str, Any] = {"topology": top.name, "holds": holds}
            if d is not None:
                entry["delay"] = d
            entry["failed"] = [
                {"lambda": _lam(lam[i]), "inequalities": f} for i, f in enumerate(fails) if f
            ]
            per.append(entry)
            rho = spectral_radius(X)
            # independent second test: the roots of Q_λ per eigenvalue, and Schur–Cohn
            root_rho = float(quadratic_root_moduli(lam, a_eff, g.beta, g.T).max())
            sc = bool(schur_cohn_stable(lam, a_eff, g.beta, g.T).all())
            if abs(rho - 1.0) > 1e-6:
                agrees &= holds == (rho < 1.0)
                sc_agrees &= sc == (rho < 1.0)
            worst_rho = max(worst_rho, rho)
            s_entry: dict[str, Any] = {"topology": top.name, "rho": rho, "rho_roots": root_rho}
            if d is not None:
                s_entry["delay"] = d
            spectral.append(s_entry)
    name = "theorem-1" if fleet.delay is None else "theorem-2"
    eqs = "(11)–(13)" if fleet.delay is None else "(19)–(21)"
    failing = [
        f"{e['topology']}" + (f" d={e['delay']}" if "delay" in e else "")
        for e in per
        if not e["holds"]
    ]
    summary = f"paper's Theorem {'1' if fleet.delay is None else '2'} {eqs} " + (
        "holds" if all_hold else "fails for " + ", ".join(failing[:6])
    )
    theorem = Check(name, all_hold, summary, {"per_mode": per}, paper=True)
    which = "ρ(P) of (10)" if fleet.delay is None else "ρ(S) of the paper's model (18)"
    spec = Check(
        "spectral",
        worst_rho < 1.0 - tol,
        f"{which}: max {worst_rho:.6f}"
        + ("" if agrees else " — DISAGREES with the theorem (a bug, please report)"),
        {
            "rho": worst_rho,
            "per_mode": spectral,
            "agrees_with_theorem": agrees,
            "schur_cohn_agrees": sc_agrees,
        },
        paper=fleet.delay is not None,
    )
    return theorem, spec


def _modes(fleet: FleetConfig, g: Gains) -> list[Mode]:
    out = []
    for top in fleet.topologies:
        if fleet.delay is None:
            P = closed_loop_matrix(top.M, g.alpha, g.beta, g.T)
            out.append(Mode(top, None, P, P))
        else:
            dm = fleet.delay.max
            for d in fleet.delay.values:
                out.append(
                    Mode(
                        top,
                        d,
                        reduced_delay_matrix(top, g.alpha, g.beta, g.T, d, dm),
                        lifted_delay_matrix(top, g.alpha, g.beta, g.T, d, dm),
                    )
                )
    return out


def _switching_check(sa: SwitchingAnalysis, what: str, extra: Mapping[str, Any]) -> Check:
    if sa.verdict == "stable":
        s = f"{what}: stable, JSR ≤ {sa.upper:.6f} ({sa.upper_method})"
    elif sa.verdict == "unstable":
        assert sa.witness is not None
        s = (
            f"{what}: unstable, the sequence {_fmt_seq(sa.witness.sequence)} grows "
            f"×{sa.witness.growth:.6f} per step"
        )
    else:
        s = f"{what}: undecided, {sa.lower:.6f} ≤ JSR ≤ {sa.upper:.6f}"
    data: dict[str, Any] = {
        "lower": sa.lower,
        "upper": sa.upper if math.isfinite(sa.upper) else None,
        "gamma": sa.gamma,
        "upper_method": sa.upper_method,
        "rho_per_mode": list(sa.rho),
        "search_depth": sa.search.depth,
        "products": sa.search.products,
        "stopped_by": sa.search.stopped_by,
        "sdp_solves": sa.solves,
        "seconds": round(sa.seconds, 3),
        "notes": list(sa.notes),
    }
    data.update(extra)
    return Check("switching", sa.verdict == "stable", s, data)


def certify(fleet: FleetConfig, options: CertifyOptions | None = None) -> CertifyResult:
    """Certify one fleet: never "certified" without a verified certificate.

    With ``options.simulate`` (the default) the verdict is then confirmed by simulating the
    closed loop (7) + (9)/(17): worst cases (every constant delay, the maximum delay, each
    topology held, the witness replayed) as well as random delays and switching. A simulation
    that contradicts the verdict is reported as an internal inconsistency and the verdict drops
    to inconclusive.

    Raises
    ------
    ConfigError
        If the gains are incomplete.
    """
    opt = options or CertifyOptions()
    result = _decide(fleet, opt)
    if not opt.simulate:
        return result
    return _confirm(fleet, result, opt)


def _scenarios(
    fleet: FleetConfig, result: CertifyResult
) -> list[tuple[str, list[int] | None, list[int] | None, bool]]:
    """(label, delay pattern, topology pattern, must show the verdict) for the confirming runs.

    Patterns repeat cyclically; None means random (delays uniform in the bound every step,
    topologies held for the dwell time). The last flag marks the scenario that decides agreement
    for a rejected file: the witness replay.
    """
    names = [t.name for t in fleet.topologies]
    delay = fleet.delay
    out: list[tuple[str, list[int] | None, list[int] | None, bool]] = []
    w = result.witness
    if w is not None:
        kind = w["kind"]
        if kind in ("unreachable", "eigenvalue"):
            out.append(
                (
                    f"witness: topology {w['topology']} held",
                    [delay.max] if delay else None,
                    [names.index(w["topology"])],
                    True,
                )
            )
        elif kind == "delay":
            topo = [names.index(w["topology"])] if "topology" in w else [0]
            out.append(
                (f"witness: delay {_fmt_seq(w['sequence'])}", list(w["sequence"]), topo, True)
            )
        elif kind == "switching":
            seq = [names.index(x) for x in w["sequence"]]
            out.append(
                (
                    f"witness: topologies {_fmt_seq(w['sequence'])}",
                    [delay.max] if delay else None,
                    seq,
                    True,
                )
            )
        elif kind == "switching-delay":
            out.append(
                (
                    f"witness: {_fmt_seq(w['sequence'])}",
                    [x["delay"] for x in w["sequence"]],
                    [names.index(x["topology"]) for x in w["sequence"]],
                    True,
                )
            )
    delays = list(delay.values) if delay else [None]
    for ti, name in enumerate(names):
        for d in delays:
            label = (f"topology {name} held" if len(names) > 1 else "fixed topology") + (
                f", constant delay {d}" if d is not None else ""
            )
            out.append((label, [d] if d is not None else None, [ti], False))
    if (delay is not None and delay.varying) or len(names) > 1:
        out.append(
            (
                "random delays and switching" if len(names) > 1 else "random delays",
                None,
                None,
                False,
            )
        )
    return out


def _confirm(fleet: FleetConfig, result: CertifyResult, opt: CertifyOptions) -> CertifyResult:
    """Simulate the loop in every scenario of `_scenarios` and check it agrees with the verdict."""
    from dataclasses import replace

    from auvform.simulate import growth_of, simulate_core

    g = fleet.gains
    scen = _scenarios(fleet, result)
    if result.verdict == "invalid" or not scen:
        return result
    # long enough to see the verdict: several settling times, or many e-foldings of the witness
    if result.verdict == "certified":
        rate = result.rate if result.rate is not None else 0.999
        steps = int(min(20000, max(400, 4 * settling_samples(rate))))
    else:
        growth = (result.witness or {}).get("growth") or (result.witness or {}).get("rho") or 1.01
        steps = int(min(20000, max(400, math.ceil(30.0 / math.log(max(growth, 1.0015))))))
    if opt.simulation_steps is not None:
        steps = opt.simulation_steps
    seeds = 3
    R = len(scen) * seeds
    rng = np.random.default_rng(opt.seed)
    n = fleet.followers
    names = [t.name for t in fleet.topologies]
    dwell = fleet.switching.dwell if fleet.switching and fleet.switching.dwell else 1
    delays = None
    if fleet.delay is not None:
        delays = np.empty((R, steps), dtype=np.int64)
    topo = np.empty((R, steps), dtype=np.int64)
    for s_i, (_label, dpat, tpat, _) in enumerate(scen):
        for j in range(seeds):
            r = s_i * seeds + j
            if delays is not None:
                if dpat is None:
                    delays[r] = rng.integers(fleet.delay.min, fleet.delay.max + 1, size=steps)
                else:
                    delays[r] = np.resize(np.array(dpat), steps)
            if tpat is None:
                k = 0
                while k < steps:
                    hold = dwell + int(rng.integers(0, dwell + 1))
                    topo[r, k : k + hold] = rng.integers(0, len(names))
                    k += hold
            else:
                topo[r] = np.resize(np.array(tpat), steps)
    t = np.arange(steps + 1) * g.T
    lx = (0.7 * t)[:, None]  # one axis; the leader at constant velocity as in (8)
    lv = np.full((steps + 1, 1), 0.7)
    x0 = rng.normal(0.0, 5.0, size=(R, n, 1))
    v0 = rng.normal(0.0, 1.0, size=(R, n, 1))
    core = simulate_core(
        np.array([tp.leader_links for tp in fleet.topologies]),
        np.array([tp.adjacency for tp in fleet.topologies]),
        g.alpha,
        g.beta,
        g.T,
        lx,
        lv,
        np.zeros((n, 1)),
        x0,
        v0,
        delays,
        topo if len(names) > 1 else None,
        keep_run0=False,
    )
    err, div = core["error"], core["diverged_at"]
    rows = []
    agrees = True
    for s_i, (label, _d, _t, decisive) in enumerate(scen):
        worst_growth, worst_ratio, first_div = 0.0, 0.0, None
        for j in range(seeds):
            r = s_i * seeds + j
            last = err.shape[1] - 1 if math.isnan(div[r]) else round(div[r] / g.T)
            e = err[r, : last + 1]
            worst_growth = max(worst_growth, growth_of(e, floor=1e-9 * float(e[0])))
            worst_ratio = max(worst_ratio, float(e[-1] / max(e[0], 1e-300)))
            if not math.isnan(div[r]):
                first_div = div[r] if first_div is None else min(first_div, div[r])
        decays = first_div is None and worst_growth < 1.0 and worst_ratio < 0.05
        if result.verdict == "certified":
            ok = decays
        elif result.verdict == "rejected" and decisive:
            ok = not decays and (worst_growth > 1.0 or first_div is not None or worst_ratio > 0.1)
        else:
            ok = None
        if ok is False:
            agrees = False
        rows.append(
            {
                "scenario": label,
                "growth_per_step": worst_growth,
                "final_over_initial": worst_ratio,
                "diverged_at": first_div,
                "decays": decays,
                "agrees": ok,
            }
        )
    informative = result.verdict not in ("certified", "rejected")
    if result.verdict == "certified":
        summary = (
            f"{len(scen)} scenarios × {seeds} seeds, {steps} steps: every run decays"
            if agrees
            else "a run does NOT decay although the loop is certified"
        )
    elif result.verdict == "rejected":
        dec = (
            next(r for r in rows if r["agrees"] is not None)
            if any(r["agrees"] is not None for r in rows)
            else None
        )
        summary = (
            (
                f"witness replayed: {dec['scenario']}, growth ×{dec['growth_per_step']:.5f} per step"
                + (
                    f", diverged at {dec['diverged_at']:.1f} s"
                    if dec["diverged_at"] is not None
                    else ""
                )
            )
            if dec is not None and agrees
            else "the witness does NOT show in simulation"
        )
    else:
        worst = max(rows, key=lambda r: r["growth_per_step"])
        summary = f"informative only: worst scenario {worst['scenario']}, growth ×{worst['growth_per_step']:.5f} per step"
    check = Check(
        "simulation",
        None if informative else agrees,
        summary,
        {"steps": steps, "runs": R, "scenarios": rows},
    )
    checks = (*result.checks, check)
    if agrees or informative:
        return replace(result, checks=checks)
    return replace(
        result,
        checks=checks,
        verdict="inconclusive",
        message=(
            f"internal inconsistency, please report: the analysis says {result.verdict} but the "
            f"simulation disagrees ({summary}); {result.message}"
        ),
    )


def _decide(fleet: FleetConfig, opt: CertifyOptions) -> CertifyResult:
    """The verdict from the analysis alone (see `certify`)."""
    tol = opt.tol
    g = _complete_gains(fleet)
    delay = fleet.delay
    checks: list[Check] = []
    certificates: list[tuple[str, QuadraticCertificate, tuple[np.ndarray, ...]]] = []
    base = {"file": fleet.path, "name": fleet.name, "T": g.T}
    gains_line = fleet.line_of("gains")

    def result(verdict: str, message: str, witness=None, rate=None, line=None, key=None):
        return CertifyResult(
            checks=tuple(checks),
            verdict=verdict,
            message=message,
            witness=witness,
            rate=rate,
            line=line if line is not None else gains_line,
            key=key if key is not None else "gains",
            certificates=tuple(certificates),
            **base,
        )

    # -- reachability (graph search, not a tiny eigenvalue)
    unreachable = {t.name: unreachable_followers(t) for t in fleet.topologies}
    bad = [(i, t) for i, t in enumerate(fleet.topologies) if unreachable[t.name]]
    checks.append(
        Check(
            "reachability",
            not bad,
            "every follower has a path to the leader"
            if not bad
            else "; ".join(
                f"{t.name}: follower{'s' if len(unreachable[t.name]) > 1 else ''} "
                f"{', '.join(map(str, unreachable[t.name]))} cannot reach the leader"
                for _, t in bad
            ),
            {"unreachable": {k: list(v) for k, v in unreachable.items()}},
        )
    )
    theorem, spec = _theorem_check(fleet, g, tol)
    checks += [theorem, spec]
    paper_says = "holds" if theorem.holds else "fails"
    paper_name = "Theorem 1" if delay is None else "Theorem 2"
    modes = _modes(fleet, g)

    if bad:
        i, t = bad[0]
        followers = list(unreachable[t.name])
        return result(
            "rejected",
            f"followers {', '.join(map(str, followers))} of topology {t.name!r} receive nothing "
            f"that leads back to the leader, so their error never decays "
            f"(the paper's {paper_name} {paper_says})",
            witness={"kind": "unreachable", "topology": t.name, "followers": followers},
            line=fleet.line_of(f"topologies[{i}]"),
            key=f"topologies[{i}]",
        )

    rho_modes = [spectral_radius(m.full) for m in modes]
    if delay is not None:
        per_d: dict[str, float] = {}
        for m, r in zip(modes, rho_modes):
            per_d[str(m.delay)] = max(per_d.get(str(m.delay), 0.0), r)
        checks.append(
            Check(
                "lifted-delay",
                all(r < 1 - tol for r in rho_modes),
                "exact loop of (17), constant delay: "
                + ", ".join(f"ρ(Φ_{d}) = {r:.6f}" for d, r in per_d.items()),
                {
                    "rho": per_d,
                    "per_mode": [
                        {"topology": m.topology.name, "delay": m.delay, "rho": r}
                        for m, r in zip(modes, rho_modes)
                    ],
                    "dimension": int(modes[0].full.shape[0]),
                },
            )
        )

    # -- a single mode that is unstable on its own: an exact, replayable witness
    worst = int(np.argmax(rho_modes))
    if rho_modes[worst] > 1 + tol:
        m = modes[worst]
        if m.delay is None:
            lam = eigenvalues(m.topology)
            roots = quadratic_root_moduli(lam, g.alpha, g.beta, g.T)
            j = int(np.argmax(roots))
            witness = {
                "kind": "eigenvalue",
                "topology": m.topology.name,
                "lambda": _lam(lam[j]),
                "rho": rho_modes[worst],
            }
            msg = (
                f"topology {m.topology.name!r} is unstable on its own: eigenvalue "
                f"λ = {lam[j].real:.4g}{lam[j].imag:+.4g}j of B + L gives ρ(P) = "
                f"{rho_modes[worst]:.6f} (the paper's Theorem 1 {paper_says})"
            )
            return result("rejected", msg, witness=witness)
        witness = {"kind": "delay", "sequence": [m.delay], "rho": rho_modes[worst]}
        if len(fleet.topologies) > 1:
            witness["topology"] = m.topology.name
        msg = (
            ("the paper's Theorem 2 holds, but " if theorem.holds else "")
            + f"the loop of controller (17) diverges with a constant delay of {m.delay} "
            f"sample{'s' if m.delay != 1 else ''} (ρ(Φ_{m.delay}) = {rho_modes[worst]:.6f})"
            + (f" on topology {m.topology.name!r}" if len(fleet.topologies) > 1 else "")
        )
        return result("rejected", msg, witness=witness, line=fleet.line_of("delay"), key="delay")

    # -- one mode, or constant unknown delay on a fixed topology: exact per-mode test
    exact_per_mode = len(modes) == 1 or (
        delay is not None and not delay.varying and len(fleet.topologies) == 1
    )
    if exact_per_mode:
        worst_rho = max(rho_modes)
        if worst_rho >= 1 - tol:
            return result(
                "inconclusive",
                f"numerically marginal: ρ = {worst_rho:.10f} is within {tol:g} of 1",
            )
        gammas = []
        exact_modes = []
        for m, r in zip(modes, rho_modes):
            cert = lyapunov_certificate(m.matrix)
            label = m.topology.name if m.delay is None else f"delay-{m.delay}"
            if cert is not None and cert.gamma < 1 - tol:
                certificates.append((label, cert, (m.matrix,)))
                gammas.append(cert.gamma)
                continue
            # floating point cannot vouch for it: decide in exact rational arithmetic
            exact = exact_mode_stable(m.topology, g.alpha, g.beta, g.T, m.delay)
            if exact is None:
                return result(
                    "inconclusive",
                    f"ρ = {r:.6f} < 1 but no Lyapunov function verified below 1 and the mode is "
                    "too large for exact arithmetic (numerically fragile)",
                )
            if not exact:
                return result(
                    "inconclusive",
                    f"numerically fragile: floating point gives ρ = {r:.10f} < 1, but exact "
                    f"arithmetic finds a root of the characteristic polynomial of mode {label} "
                    "on or outside the unit circle",
                )
            exact_modes.append(label)
        what = (
            "fixed topology" if delay is None else f"constant delay in [{delay.min}, {delay.max}]"
        )
        if gammas:
            checks.append(
                Check(
                    "lyapunov",
                    True,
                    f"{what}: verified Lyapunov function per mode, ‖·‖_P ≤ {max(gammas):.6f}"
                    + (f" ({len(gammas)} of {len(modes)} modes)" if exact_modes else ""),
                    {"gamma": max(gammas), "modes": len(gammas)},
                )
            )
        if exact_modes:
            checks.append(
                Check(
                    "exact",
                    True,
                    f"Schur stable in exact rational arithmetic (characteristic polynomial, "
                    f"Schur–Cohn): {', '.join(exact_modes)}",
                    {"modes": exact_modes},
                )
            )
        msg = f"{what}: ρ = {worst_rho:.6f} < 1" + (
            f"; the paper's {paper_name} {paper_says}"
            + (" (but it is not evidence for controller (17))" if delay is not None else "")
        )
        if delay is not None and not theorem.holds:
            msg = (
                f"the paper's Theorem 2 fails, yet the loop of controller (17) is stable for every "
                f"constant delay in [{delay.min}, {delay.max}] (max ρ(Φ_d) = {worst_rho:.6f})"
            )
        return result("certified", msg, rate=worst_rho)

    # -- several modes: a switched system
    groups: list[tuple[str, list[Mode]]]
    if delay is not None and not delay.varying:
        groups = [(f"delay {d}", [m for m in modes if m.delay == d]) for d in delay.values]
    else:
        groups = [("all", modes)]
    analyses = []
    for gname, group in groups:
        sa = analyze_switching(
            [m.matrix for m in group],
            [m.label for m in group],
            tol=tol,
            max_depth=opt.search_depth,
            time_budget=opt.time_budget / len(groups),
            replay_matrices=[m.full for m in group],
            quick=opt.quick,
        )
        analyses.append((gname, group, sa))
    what = (
        "alterable topology"
        if delay is None
        else ("time-varying delay" if len(fleet.topologies) == 1 else "topology and delay")
    )
    if delay is not None and not delay.varying:
        what = "alterable topology, constant delay"
    dwell_note: dict[str, Any] = {}
    dwell = fleet.switching.dwell if fleet.switching else None
    unstable = [a for a in analyses if a[2].verdict == "unstable"]
    undecided = [a for a in analyses if a[2].verdict == "unknown"]
    if unstable or undecided:
        if delay is None and len(fleet.topologies) > 1:
            dr = dwell_time_bound(
                [m.matrix for m in modes], dwell, time_budget=min(10.0, opt.time_budget)
            )
            dwell_note = {
                "dwell": dr.requested,
                "dwell_certified": dr.certified,
                "smallest_certified_dwell": dr.smallest_certified,
                "dwell_method": dr.method,
            }
        elif dwell is not None:
            dwell_note = {
                "dwell": dwell,
                "dwell_certified": None,
                "dwell_note": "dwell time is only exploited for topology switching without delay",
            }
    for gname, _group, sa in analyses:
        checks.append(
            _switching_check(sa, what if gname == "all" else f"{what} {gname}", dwell_note)
        )
        if sa.certificate is not None and sa.verdict == "stable":
            certificates.append((gname, sa.certificate, tuple(m.matrix for m in _group)))
    if "dwell_method" in dwell_note:
        req, small = dwell_note["dwell"], dwell_note["smallest_certified_dwell"]
        smallest = f"smallest certified dwell: {small}" if small else "no dwell time certified"
        checks.append(
            Check(
                "dwell",
                dwell_note["dwell_certified"],
                (
                    f"switching no faster than every {req} samples: "
                    + ("certified" if dwell_note["dwell_certified"] else "not certified")
                    if req is not None
                    else "no dwell time in the file"
                )
                + f"; {smallest} ({dwell_note['dwell_method']})",
                dict(dwell_note),
            )
        )
    upper = max(a[2].upper for a in analyses)
    lower = max(a[2].lower for a in analyses)
    per_mode_ok = (
        "every topology is stable alone"
        if delay is None
        else (
            "every constant delay is stable"
            if len(fleet.topologies) == 1
            else "every mode is stable alone"
        )
    )

    if dwell_note.get("dwell_certified"):
        return result(
            "certified",
            f"{per_mode_ok}; arbitrary switching is not proven stable, but switching no faster "
            f"than every {dwell} samples is (smallest certified dwell: "
            f"{dwell_note['smallest_certified_dwell']})",
            rate=None,
            line=fleet.line_of("switching"),
            key="switching",
        )
    if unstable:
        gname, _g, sa = unstable[0]
        w = sa.witness
        assert w is not None
        if delay is None:
            wit = {"kind": "switching", "sequence": list(w.sequence)}
            arrow = "→".join(str(s) for s in w.sequence[:8]) + ("→…" if len(w.sequence) > 8 else "")
            msg = (
                f"{per_mode_ok} (the paper's Theorem 1 {paper_says} for each), but switching "
                f"{arrow}, repeated, diverges (×{w.growth:.5f} per step)"
            )
            key, line = "topologies", fleet.line_of("topologies")
        elif len(fleet.topologies) == 1:
            wit = {"kind": "delay", "sequence": [s["delay"] for s in w.sequence]}
            msg = (
                ("the paper's Theorem 2 holds, but " if theorem.holds else f"{per_mode_ok}, but ")
                + f"the loop of controller (17) diverges when the delay follows "
                f"{_fmt_seq([s['delay'] for s in w.sequence])}, … (×{w.growth:.5f} per step)"
            )
            key, line = "delay", fleet.line_of("delay")
        else:
            wit = {"kind": "switching-delay", "sequence": list(w.sequence)}
            msg = (
                f"{per_mode_ok}, but the (topology, delay) sequence {_fmt_seq(w.sequence)}, "
                f"repeated, diverges (×{w.growth:.5f} per step)"
            )
            key, line = "topologies", fleet.line_of("topologies")
        wit.update({"growth": w.growth, "replayed_growth": w.replayed_growth})
        if dwell_note.get("smallest_certified_dwell"):
            msg += (
                f"; switching no faster than every {dwell_note['smallest_certified_dwell']} "
                "samples is certified"
            )
        return result("rejected", msg, witness=wit, line=line, key=key)
    if undecided:
        msg = (
            f"{per_mode_ok}, but stability under {what} is not proven either way: "
            f"{lower:.6f} ≤ JSR ≤ {upper:.6f}"
        )
        notes = [n for a in undecided for n in a[2].notes]
        if notes:
            msg += f" ({notes[0]}; raise --search-depth or --time-budget)"
        if dwell_note.get("smallest_certified_dwell"):
            msg += (
                f"; switching no faster than every {dwell_note['smallest_certified_dwell']} "
                "samples is certified"
            )
        return result("inconclusive", msg)
    paper_part = f"the paper's {paper_name} {paper_says}"
    if delay is not None:
        paper_part += " (not evidence for controller (17))"
    return result(
        "certified",
        f"{what}: stable under every switching sequence, JSR ≤ {upper:.6f} "
        f"(verified common Lyapunov function); {paper_part}",
        rate=upper,
    )
