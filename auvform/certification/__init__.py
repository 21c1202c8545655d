"""The verdict: certified (a proof), rejected (a proven, replayable witness) or inconclusive.

`certify` runs the deciders of `auvform.certification.deciders` in order and then, unless asked
not to, confirms the verdict by simulation (`auvform.certification.confirm`). The paper's
Theorems 1 and 2 are always evaluated and reported as the paper's, beside the checks that decide.
A result within ``tol`` of ρ = 1 is never certified. The mathematics is in docs/theory.md.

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

from dataclasses import replace

from auvform.certification.deciders import Context, decide
from auvform.certification.evidence import (
    CertificateEvidence,
    CertifyOptions,
    CertifyResult,
    Check,
    DelayWitness,
    DwellWitness,
    EigenvalueWitness,
    InputProblem,
    ModeRef,
    ProductWitness,
    Run,
    SwitchingWitness,
    UnreachableWitness,
    Verdict,
    Witness,
)
from auvform.certification.modes import Gains3
from auvform.config import ConfigError, FleetConfig

__all__ = [
    "CertificateEvidence",
    "CertifyOptions",
    "CertifyResult",
    "Check",
    "DelayWitness",
    "DwellWitness",
    "EigenvalueWitness",
    "InputProblem",
    "ModeRef",
    "ProductWitness",
    "Run",
    "SwitchingWitness",
    "UnreachableWitness",
    "Verdict",
    "Witness",
    "certify",
    "complete_gains",
    "internal_error_result",
    "invalid_result",
]


def complete_gains(fleet: FleetConfig) -> Gains3:
    """The gains of the file, all three present, or a ConfigError naming the missing one."""
    g = fleet.gains
    if g.alpha is None and g.beta is None and g.T is None and fleet.line_of("gains") is None:
        raise ConfigError(
            fleet.path,
            1,
            "gains",
            "missing (give gains: {alpha: A, beta: B, T: T} in the file, or --alpha, --beta "
            "and --T)",
            1,
        )
    for k in ("alpha", "beta", "T"):
        if getattr(g, k) is None:
            line, column = fleet.position_of("gains")
            raise ConfigError(
                fleet.path,
                line or 1,
                f"gains.{k}",
                f"missing (give it in the file or with --{k})",
                column if line else 1,
            )
    assert g.alpha is not None and g.beta is not None and g.T is not None
    return Gains3(float(g.alpha), float(g.beta), float(g.T))


def invalid_result(error: ConfigError) -> CertifyResult:
    """The result for a file that could not be loaded: the first problem as the message and
    position, and every problem the loader found in ``errors``."""
    return CertifyResult(
        file=error.file,
        name="",
        verdict="invalid",
        checks=(),
        witness=None,
        message=str(error),
        line=error.line,
        key=error.key or None,
        column=error.column,
        errors=tuple(
            InputProblem(e.file, e.line, e.column, e.key, e.message, str(e)) for e in error.errors
        ),
        errors_truncated=error.truncated,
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


SMALL_MODES = 256
"""Largest analysis matrix (P of (10) or the reduced lift) certified with one BLAS thread: below
it every operation is too small for a second thread to pay, and on a busy machine each call
would wait for it (a 24 × 24 triangular solve: 18 ms instead of 0.1 ms at load 9)."""


def _small(fleet: FleetConfig) -> bool:
    n = fleet.followers
    return (2 * n if fleet.delay is None else n * (fleet.delay.max + 2)) <= SMALL_MODES


def certify(fleet: FleetConfig, options: CertifyOptions | None = None) -> CertifyResult:
    """Certify one fleet: never "certified" without a verified certificate or exact proof.

    With ``options.simulate`` (the default) the verdict is then confirmed by simulating the
    closed loop (7) + (9)/(17) in its worst cases and at random. The simulation never overrules
    a proof: when it cannot confirm within its length (a long transient, a rate within 10⁻⁶ of
    1) it says so beside the verdict.

    Raises
    ------
    ConfigError
        If the gains are incomplete.
    """
    opt = options or CertifyOptions()
    from auvform.effort import effort

    with effort(opt.effort):  # every work budget times --effort (None: the caller's factor)
        return _certify(fleet, opt)


def _certify(fleet: FleetConfig, opt: CertifyOptions) -> CertifyResult:
    g = complete_gains(fleet)
    ctx = Context(fleet, g, opt)
    if _small(fleet):
        from auvform._threads import single_blas

        with single_blas():  # hundreds of small matrix operations (auvform._threads)
            out = decide(ctx)
    else:
        out = decide(ctx)
    d = out.decision
    line, column = (fleet.line_of(d.key), fleet.columns.get(d.key)) if d.key else (None, None)
    if line is None:
        line, column = fleet.line_of("gains"), fleet.columns.get("gains")
    result = CertifyResult(
        file=fleet.path,
        name=fleet.name,
        verdict=d.verdict,
        checks=out.checks,
        witness=d.witness,
        message=d.message,
        line=line,
        column=column,
        key=d.key,
        rate=d.rate,
        kappa=d.kappa,
        gamma=d.gamma,
        T=g.T,
        method=d.method,
        certificates=d.certificates,
        notes=out.notes,
        delay_model=None if fleet.delay is None else fleet.delay.model,
    )
    if fleet.sparse:  # the sampled sparse simulation is `auvform simulate`'s, not a check here
        note = (
            "large fleet: decided on the sparse representation of the modes (docs/theory.md "
            "§8), without a confirming simulation"
        )
        return replace(result, notes=(*result.notes, note))
    if not opt.simulate:
        return result
    from auvform.certification.confirm import confirm

    return confirm(fleet, result, opt)
