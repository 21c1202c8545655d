"""Figures in the style of the paper's Figures 3–18 (matplotlib, PNG and SVG).

Imported only by the commands that draw, so the rest of auvform never pays for matplotlib.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from auvform.simulate import CHANNELS, SimulationResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from auvform.sweep import SweepResult

__all__ = ["error_axis_limits", "plot_actuators", "plot_margins", "plot_simulation", "plot_sweep"]

SCHEDULE_ZOOM = 120
"""Samples shown in the zoomed step plot of a schedule."""

ERROR_DECADES = 3.0
"""Decades below the tolerance shown on an error axis (below that is rounding, not formation)."""


def error_axis_limits(errors: np.ndarray, tolerance: float) -> tuple[float, float]:
    """The useful range of an error axis: from the smallest error reached (but at most
    `ERROR_DECADES` decades below the tolerance) to a little above the largest error."""
    e = np.asarray(errors, dtype=float)
    e = e[np.isfinite(e) & (e > 0)]
    if e.size == 0:
        return tolerance / 10, tolerance * 10
    top = max(float(e.max()), tolerance) * 2.0
    floor = tolerance * 10.0**-ERROR_DECADES
    bottom = max(float(e.min()), floor) / 2.0
    return min(bottom, tolerance / 2.0), top


def _fitted(points: np.ndarray, pad: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Axis limits that hold every (finite) point with a margin of ``pad`` of the span (at
    least 1 m, so a straight line still has a visible band)."""
    p = np.asarray(points, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1)]
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.maximum(hi - lo, 1.0)
    return lo - pad * span, hi + pad * span


def _varies(*traces: np.ndarray) -> bool:
    """Whether any trace changes at all (a panel of constants shows nothing: left out)."""
    for x in traces:
        a = np.asarray(x, dtype=float)
        a = a[np.isfinite(a)]
        if a.size and float(a.max() - a.min()) > 1e-9 * max(1.0, float(np.abs(a).max())):
            return True
    return False


def _use_agg() -> None:
    """Select the non-interactive backend before `matplotlib.pyplot` is first imported."""
    import matplotlib

    matplotlib.use("Agg")


def _save(fig: Figure, outdir: Path, stem: str, formats: tuple[str, ...]) -> list[Path]:
    """``outdir/stem.EXT`` for each format, each written atomically (`auvform.safeio`)."""
    from auvform.report.outputs import save_figure

    return save_figure(fig, outdir, stem, formats, dpi=120, bbox_inches="tight")


def _plot_trajectories(
    r: SimulationResult, out: Path, title: str, formats: tuple[str, ...]
) -> list[Path]:
    """The leader's and followers' paths (3-D, or 2-D with the formation at a few instants)."""
    import matplotlib.pyplot as plt

    written: list[Path] = []
    n = r.followers.shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    # trajectories
    if r.dims == 3:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        ax.plot(*r.leader[:, :3].T, "k-", lw=1.5, label="leader")
        for i in range(n):
            ax.plot(
                *r.followers[:, i, :3].T, lw=1, color=colors[i % len(colors)], label=f"AUV{i + 1}"
            )
        ax.set_zlabel("z (m)")
    else:
        fig, ax = plt.subplots(figsize=(7, 6))
        ax.plot(r.leader[:, 0], r.leader[:, 1], "k-", lw=1.5, label="leader")
        for i in range(n):
            ax.plot(
                r.followers[:, i, 0],
                r.followers[:, i, 1],
                lw=1,
                color=colors[i % len(colors)],
                label=f"AUV{i + 1}",
            )
        # the formation at a few instants: leader and followers, one grey dot each
        snaps = np.linspace(0, r.t.size - 1, 6).astype(int)[1:]
        for j, k in enumerate(snaps):
            pts = np.vstack([r.leader[k, :2], r.followers[k, :, :2]])
            ax.plot(pts[:, 0], pts[:, 1], "o", ms=3, color="0.4",
                    label=None if j else "positions at t = "
                    + ", ".join(f"{r.t[i]:.0f}" for i in snaps) + " s")  # fmt: skip
        # equal scales, the axes fitted to the data (the box takes the shape, not the limits)
        ax.set_aspect("equal", adjustable="box")
        lo, hi = _fitted(np.concatenate([r.leader[:, :2], r.followers[:, :, :2].reshape(-1, 2)]))
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{title} trajectories".strip())
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    written += _save(fig, out, "trajectory", formats)
    plt.close(fig)
    return written


def _plot_states(
    r: SimulationResult, out: Path, title: str, formats: tuple[str, ...]
) -> list[Path]:
    """Each position and velocity channel of the leader and followers over time."""
    import matplotlib.pyplot as plt

    written: list[Path] = []
    n = r.followers.shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    # position and velocity states
    for name, data, lead in (
        ("positions", r.followers, r.leader),
        ("velocities", r.follower_velocity, r.leader_velocity),
    ):
        # channels where something moves (a 2-D path leaves z and θ at zero: no panel)
        shown = [ch for ch in range(5) if _varies(lead[:, ch], data[:, :, ch])] or [0]
        fig, axes = plt.subplots(
            len(shown), 1, figsize=(8, 2 * len(shown) + 0.8), sharex=True, squeeze=False
        )
        axes = axes[:, 0]
        for ch, ax in zip(shown, axes):
            ax.plot(r.t, lead[:, ch], "k-", lw=1.2, label="leader")
            for i in range(n):
                ax.plot(
                    r.t, data[:, i, ch], lw=0.9, color=colors[i % len(colors)], label=f"AUV{i + 1}"
                )
            unit = "rad" if ch >= 3 else "m"
            ax.set_ylabel(f"{CHANNELS[ch]} ({unit}{'/s' if name == 'velocities' else ''})")
        # above the panels, so it hides no curve
        axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=7, ncol=n + 1,
                       frameon=False)  # fmt: skip
        axes[-1].set_xlabel("t (s)")
        left_out = [CHANNELS[ch] for ch in range(5) if ch not in shown]
        note = f" ({', '.join(left_out)}: constant, not shown)" if left_out else ""
        fig.suptitle(f"{title} {name}{note}".strip())
        written += _save(fig, out, name, formats)
        plt.close(fig)
    return written


def constant_velocity_steps(r: SimulationResult) -> int:
    """The last sample k up to which the error system is autonomous, z(j+1) = A z(j) for j < k,
    as the certificate assumes (8): the leader's velocity (x, y, z) is the same at samples
    0..k (its change from sample m − 1 to m forces z(m))."""
    v = r.leader_velocity[:, :3]
    moved = np.abs(v - v[0]).max(axis=1) > 1e-9 * (1.0 + float(np.abs(v[0]).max()))
    return int(np.argmax(moved)) - 1 if moved.any() else int(v.shape[0]) - 1


def error_bound(
    r: SimulationResult, bound: tuple[float, float] | None, delay: bool
) -> tuple[np.ndarray, str] | tuple[None, str]:
    """The certified bound on the plotted errors, κγᵏ‖z(0)‖, over the samples it holds on, and
    its legend label; or None and why none is drawn.

    Without delay each channel's error state z = [E; F] (position and velocity errors of every
    follower) obeys z(k+1) = A z(k) while the leader's velocity is constant, and a verified
    quadratic certificate gives ‖z(k)‖ ≤ κγᵏ‖z(0)‖ (κ = √cond P). A follower's position error
    over x, y, z is at most the norm of the three channels' states, so max_i ‖e_i(k)‖ ≤
    κγᵏ‖(z_x, z_y, z_z)(0)‖. With a delay the state is the lifted history (not drawn); after the
    leader accelerates the error is forced (the bound stops there)."""
    if bound is None:
        return None, "no certified bound (the gains are not certified)"
    if delay:
        return None, "no bound drawn: with a delay the certificate bounds the lifted history"
    if r.meta.get("plant", "double-integrator") != "double-integrator" or "_inputs" in r.meta:
        return None, "no bound drawn: the certificate is about the double integrator"
    kappa, gamma = bound
    steps = constant_velocity_steps(r)
    if steps < 1:
        return (
            None,
            "no bound drawn: the leader accelerates from the start (the bound holds at constant velocity)",
        )
    # ‖z(0)‖²: every follower's position error (x, y, z; as plotted) and velocity error
    vel0 = r.follower_velocity[0, :, :3] - r.leader_velocity[0, None, :3]
    z0 = float(np.sqrt((r.follower_error[0] ** 2).sum() + (vel0**2).sum()))
    k = np.arange(steps + 1)
    label = f"certified bound κγᵏ‖z(0)‖ (κ = {kappa:.3g}, γ = {gamma:.5f})"
    if steps < r.t.size - 1:
        label += f", while the leader's velocity is constant (to t = {r.t[steps]:.0f} s)"
    return kappa * gamma**k * z0, label


def _plot_errors(
    r: SimulationResult,
    out: Path,
    title: str,
    formats: tuple[str, ...],
    bound: tuple[float, float] | None,
    delay: bool = False,
) -> list[Path]:
    """Each follower's error norm, the runs' 5–95 % band, the tolerance and the certified bound
    κγᵏ‖z(0)‖ where it holds (`error_bound`), or a note saying why there is none."""
    import matplotlib.pyplot as plt

    written: list[Path] = []
    n = r.followers.shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i in range(n):
        ax.semilogy(
            r.t,
            np.maximum(r.follower_error[:, i], 1e-16),
            lw=1,
            color=colors[i % len(colors)],
            label=f"AUV{i + 1}",
        )
    if r.runs > 1:
        lo, hi = np.percentile(r.error, [5, 95], axis=0)
        ax.fill_between(
            r.t,
            np.maximum(lo, 1e-16),
            np.maximum(hi, 1e-16),
            color="0.85",
            label=f"5–95 % of {r.runs} runs",
        )
    curve, why = error_bound(r, bound, delay)
    if curve is not None:
        ax.semilogy(r.t[: curve.size], curve, "k--", lw=1, label=why)
    else:
        ax.text(0.01, 0.02, why, transform=ax.transAxes, fontsize=8, color="0.3")
    tol = float(r.tolerance[0])
    ax.axhline(tol, color="0.5", lw=0.8, ls=":", label=f"tolerance ({tol:.3g} m)")
    lo, hi = error_axis_limits(r.follower_error, tol)
    ax.set_ylim(lo, hi)
    ax.set_xlim(r.t[0], r.t[-1])
    ax.set_xlabel("t (s)")
    ax.set_ylabel("‖position error‖ (m)")
    ax.set_title(f"{title} formation errors".strip())
    # below the axes, so it hides no curve
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8, frameon=False)
    written += _save(fig, out, "errors", formats)
    plt.close(fig)
    return written


def _plot_schedule(
    r: SimulationResult,
    out: Path,
    title: str,
    formats: tuple[str, ...],
    in_seconds: bool = False,
) -> list[Path]:
    """The delay and topology schedules: how often each value occurs and the first samples;
    with ``in_seconds`` (the file gave its delay in seconds) the delay axis is labelled in
    seconds too: d samples stand for the delays up to d T (`auvform.config.Delay`)."""
    import matplotlib.pyplot as plt

    written: list[Path] = []
    # schedules: how often each value occurs (histogram) and the first samples (zoomed steps);
    # a random delay drawn every step drawn over the whole run is a solid block
    rows = [
        (name, vals, labels)
        for name, vals, labels in (
            ("delay d(k)", r.delays, None),
            ("topology", r.topology if len(r.topology_names) > 1 else None, r.topology_names),
        )
        if vals is not None
    ]
    if rows:
        fig, axes = plt.subplots(
            len(rows),
            2,
            figsize=(9, 2.4 * len(rows)),
            squeeze=False,
            gridspec_kw={"width_ratios": [1, 3]},
        )
        zoom = min(r.t.size - 1, SCHEDULE_ZOOM)
        for i, (name, vals, labels) in enumerate(rows):
            vals = np.asarray(vals)
            values, counts = np.unique(vals, return_counts=True)
            hax, sax = axes[i, 0], axes[i, 1]
            hax.barh(values, 100 * counts / vals.size, color="C0", height=0.6)
            hax.set_xlabel("% of samples")
            hax.set_ylabel(name)
            sax.step(r.t[:zoom], vals[:zoom], where="post", lw=1, color="C0")
            sax.set_xlim(0, r.t[zoom - 1] if zoom > 1 else 1)
            ticks = np.arange(int(values.min()), int(values.max()) + 1)
            for ax_ in (hax, sax):
                if labels is not None:
                    ax_.set_yticks(range(len(labels)), labels)
                elif in_seconds:
                    ax_.set_yticks(ticks, [f"{d} ({d * r.T:g} s)" for d in ticks])
                else:
                    ax_.set_yticks(ticks)
            if labels is None and in_seconds:
                hax.set_ylabel("delay d(k): samples (seconds)")
            sax.set_title(
                f"first {zoom} of {vals.size} samples" + (" (run 0)" if i == 0 else ""),
                fontsize=9,
            )
        axes[-1, 1].set_xlabel("t (s)")
        fig.suptitle(f"{title} schedule".strip())
        fig.tight_layout()
        written += _save(fig, out, "schedule", formats)
        plt.close(fig)
    return written


def plot_simulation(
    r: SimulationResult,
    outdir: str | Path,
    bound: tuple[float, float] | None = None,
    title: str = "",
    formats: tuple[str, ...] = ("png", "svg"),
    delay: bool = False,
    delay_in_seconds: bool = False,
) -> list[Path]:
    """Trajectories, position and velocity states (the channels that move), error norms with
    the certified bound κγᵏ‖z(0)‖ where it holds (``bound`` = (κ, γ) of a certified verdict;
    ``delay``: the fleet has one, so no bound is drawn, `error_bound`) and the schedules
    (delays also in seconds with ``delay_in_seconds``)."""
    _use_agg()
    out = Path(outdir)
    out.mkdir(exist_ok=True)  # the folder named, never its parents
    written = _plot_trajectories(r, out, title, formats)
    written += _plot_states(r, out, title, formats)
    written += _plot_errors(r, out, title, formats, bound, delay)
    written += _plot_schedule(r, out, title, formats, delay_in_seconds)
    return written


def plot_sweep(
    result: SweepResult,
    outdir: str | Path,
    best: Mapping[str, Any] | None = None,
    paper: Mapping[str, Any] | None = None,
    title: str = "",
    formats: tuple[str, ...] = ("png", "svg"),
) -> list[Path]:
    """``region.png`` (and ``.svg``) in ``outdir``: the feasible region in the (α, β) plane for
    up to four T slices, coloured by worst-case ρ, with the boundary of the paper's region, the
    best point and the file's gains.

    Each marker is drawn on the slice of its own T (the file's T, when not on the grid, on the
    nearest slice, and the panel says so); one legend below the panels, so it hides no point;
    markers on the grid's edge are not clipped.
    """
    _use_agg()
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    if result.rho is None or result.theorem is None:  # kept together (`sweep`'s keep_arrays)
        raise ValueError("the grid was too large to keep for plotting")
    g = result.grid
    Ts = g.T

    def slice_of(x: Mapping[str, Any]) -> int:
        return int(np.argmin(np.abs(Ts - x["T"])))

    must = sorted({slice_of(x) for x in (best, paper) if x})
    even = np.linspace(0, Ts.size - 1, min(4, Ts.size)).round().astype(int).tolist()
    idx = sorted(set(must + [k for k in even[::-1] if k not in must][: max(0, 4 - len(must))]))
    fig, axes = plt.subplots(
        1,
        len(idx),
        figsize=(3.6 * len(idx) + 1.2, 4.4),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    vmin = float(np.nanmin(result.rho))
    handles = {}
    for j, (ax, k) in enumerate(zip(axes[0], idx)):
        rho = np.ma.masked_where(result.rho[:, :, k] >= 1, result.rho[:, :, k]).T
        mesh = ax.pcolormesh(
            g.alpha, g.beta, rho, shading="auto", cmap="viridis_r", vmin=vmin, vmax=1.0
        )
        if g.alpha.size > 1 and g.beta.size > 1:
            ax.contour(
                g.alpha,
                g.beta,
                result.theorem[:, :, k].T.astype(float),
                levels=[0.5],
                colors="red",
                linewidths=1.2,
            )
            handles["paper"] = Line2D([], [], color="red", lw=1.2, label="paper's region")
        note = ""
        if best and slice_of(best) == k:
            verdict = best.get("verdict")
            label = "best point" + (f" ({verdict})" if verdict else " (not certified)")
            ax.plot(best["alpha"], best["beta"], "w*", ms=15, mec="k", clip_on=False, zorder=5)
            handles["best"] = Line2D(
                [], [], marker="*", color="w", mec="k", ms=12, ls="", label=label
            )
        if paper and slice_of(paper) == k:
            ax.plot(
                paper["alpha"], paper["beta"], "o", color="red", ms=7, mec="k", clip_on=False,
                zorder=5,
            )  # fmt: skip
            handles["file"] = Line2D(
                [], [], marker="o", color="red", mec="k", ls="", label="file's gains"
            )
            if abs(Ts[k] - paper["T"]) > 1e-9 * max(1.0, abs(paper["T"])):
                note = f"\n(nearest slice to the file's T = {paper['T']:g})"
        ax.set_title(f"T = {Ts[k]:.4g} s{note}", fontsize=10)
        ax.set_xlabel("α")
        if j == 0:
            ax.set_ylabel("β")
        ax.tick_params(labelsize=8)
    fig.colorbar(mesh, ax=axes[0].tolist(), label="worst-case ρ (exact; white: unstable)")
    if handles:
        fig.legend(
            handles=list(handles.values()),
            loc="outside lower center",
            ncol=len(handles),
            fontsize=9,
            frameon=False,
        )
    fig.suptitle(f"{title}: feasible region (colour) and the paper's region".strip(": "))
    out = Path(outdir)
    out.mkdir(exist_ok=True)  # the folder named, never its parents
    from auvform.report.outputs import save_figure

    paths = save_figure(fig, out, "region", formats, dpi=120)
    plt.close(fig)
    return paths


def plot_actuators(
    r: SimulationResult,
    outdir: str | Path,
    title: str = "",
    formats: tuple[str, ...] = ("png", "svg"),
) -> list[Path]:
    """Forces and fin angles the feedback linearization demands, with the limits (REMUS runs)."""
    _use_agg()
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(exist_ok=True)  # the folder named, never its parents
    demand = r.meta["_inputs"]  # (K, n, 5)
    act = r.meta["actuators"]
    names = list(act)
    t = r.t[:-1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.1 * len(names)), sharex=True)
    for j, (ax, name) in enumerate(zip(axes, names)):
        info = act[name]
        scale = 180 / np.pi if info["unit"] == "deg" else 1.0
        for i in range(demand.shape[1]):
            ax.plot(
                t,
                demand[:, i, j] * scale,
                lw=0.8,
                color=colors[i % len(colors)],
                label=f"AUV{i + 1}",
            )
        if info["limit"] is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * info["limit"], color="red", lw=1, ls="--")
            ax.set_title(
                f"{name}: limit ±{info['limit']:.3g} {info['unit']}, demanded beyond it "
                f"{100 * info['saturated_fraction']:.1f} % of the time",
                fontsize=9,
            )
        else:
            ax.set_title(
                f"{name}: VIRTUAL (a REMUS has no such thruster), peak {info['peak']:.3g} N",
                fontsize=9,
            )
        ax.set_ylabel(f"{name} ({info['unit']})")
        # the axes fitted to the data: a demand far beyond its limit on a symmetric log scale,
        # linear within the limit (a ±3·limit window showed an empty panel for the rudder)
        peak = float(np.nanmax(np.abs(demand[:, :, j] * scale))) if demand.size else 0.0
        if info["limit"] and peak > 3 * info["limit"]:
            lim = float(info["limit"])
            ax.set_yscale("symlog", linthresh=lim)
            ax.set_ylim(-1.3 * peak, 1.3 * peak)
            decades = [10.0**k for k in range(int(np.ceil(np.log10(lim * 1.01))), 20)]
            decades = [d for d in decades if 2 * lim <= d <= 1.3 * peak]  # apart from ±limit
            ticks = [-d for d in decades[::-1]] + [-lim, 0.0, lim] + decades
            ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
        elif peak > 0 or info["limit"]:
            top = 1.1 * max(peak, info["limit"] or 0.0)
            ax.set_ylim(-top, top)
    # above the panels, so it hides no curve
    axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.25), fontsize=7, ncol=4, frameon=False)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{title} inputs demanded by the feedback linearization".strip())
    paths = _save(fig, out, "actuators", formats)
    plt.close(fig)
    return paths


def plot_margins(
    m: Any,
    outdir: str | Path,
    in_seconds: bool = False,
    formats: tuple[str, ...] = ("png", "svg"),
) -> list[Path]:
    """``margins.png`` (and ``.svg``) in ``outdir``: the delay margins as bars over the delay
    bound d_max (in seconds when the file gave its delay in seconds, ``in_seconds``), and the
    gain margins as the certified ±δ of α, β, T alone and jointly, with every point tested.

    ``m`` is an `auvform.margins.Margins`. Green: certified (bars: the range certified; dots:
    the points); red crosses: the first points not certified; a dashed line: the search's
    limit (or cap). Every mark is in the legend.
    """
    _use_agg()
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from auvform.report.margins import seconds

    ok_c, bad_c = "tab:green", "tab:red"
    fig, (dax, gax) = plt.subplots(
        1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.3]}, layout="constrained"
    )
    unit = "s" if in_seconds else "samples"

    def x_of(d: int) -> float:
        v = seconds(d, m.T) if in_seconds else float(d)
        assert v is not None
        return v

    limit = 0.0
    for y, d in enumerate(reversed(m.delay)):
        if d.largest is not None:
            dax.barh(y, x_of(d.largest) - x_of(d.d_min), left=x_of(d.d_min), height=0.5,
                     color=ok_c, alpha=0.35)  # fmt: skip
        for D, v in d.tested:
            dax.plot(x_of(D), y, "o" if v == "certified" else "x", color=ok_c if v == "certified" else bad_c,
                     ms=7, mew=2, clip_on=False, zorder=3)  # fmt: skip
        limit = max(limit, x_of(d.limit))
        dax.plot([x_of(d.limit)] * 2, [y - 0.35, y + 0.35], "k--", lw=1)
    dax.set_yticks(
        range(len(m.delay)),
        [("time-varying" if d.varying else "constant") for d in reversed(m.delay)],
    )
    dax.set_ylim(-0.7, len(m.delay) - 0.3)
    dax.set_xlim(0, max(limit, 1e-9) * 1.08)
    if not in_seconds:
        from matplotlib.ticker import MaxNLocator

        dax.xaxis.set_major_locator(MaxNLocator(integer=True))
    dax.set_xlabel(f"delay bound d_max ({unit})" + (f", T = {m.T:g} s" if in_seconds else ""))
    dax.set_title("delay margins (d_min to d_max)", fontsize=10)

    names = [g.name for g in m.gains]
    labels = {
        "alpha": "α alone",
        "beta": "β alone",
        "T": "T alone",
        "joint": "jointly\n(8 corners)",
    }
    top = 0.0
    base = (m.alpha, m.beta, m.T)
    home = m.points[0].delay if m.points else None  # the file's delay: the gain searches' own
    for x, g in enumerate(m.gains):
        pct = 100 * g.delta
        gax.bar(x, 2 * pct, bottom=-pct, width=0.5, color=ok_c, alpha=0.35)
        if g.name == "joint":  # a box level: certified when all 8 corners are
            marks = [(s * 100 * d, ok) for d, ok in g.tested for s in (1, -1)]
        else:  # the points themselves: one gain moved, the others at the file's values
            j = ("alpha", "beta", "T").index(g.name)
            marks = [
                (100 * ((p.alpha, p.beta, p.T)[j] / base[j] - 1), p.verdict == "certified")
                for p in m.points
                if p.delay == home
                and all((p.alpha, p.beta, p.T)[i] == base[i] for i in range(3) if i != j)
                and (p.alpha, p.beta, p.T)[j] != base[j]
            ]
        for y, passed in marks:
            gax.plot(x, y, "o" if passed else "x", color=ok_c if passed else bad_c,
                     ms=5 if passed else 7, mew=2, zorder=3)  # fmt: skip
            top = max(top, abs(y))
    gax.axhline(0, color="k", lw=0.8)
    gax.set_xticks(
        range(len(names)),
        [labels.get(g.name, g.name) + ("\nwhole box proven" if g.whole_box_proven else "")
         for g in m.gains],
    )  # fmt: skip
    gax.set_ylim(-1.12 * max(top, 1.0), 1.12 * max(top, 1.0))
    gax.set_ylabel("relative change of the gains (%)")
    gax.set_title(f"gain margins around α = {m.alpha:g}, β = {m.beta:g}, T = {m.T:g}", fontsize=10)
    handles = [
        Patch(color=ok_c, alpha=0.35, label="certified range"),
        Line2D([], [], marker="o", color=ok_c, ls="", label="point certified"),
        Line2D([], [], marker="x", color=bad_c, mew=2, ls="", label="point not certified"),
        Line2D([], [], color="k", ls="--", lw=1, label="delay search limit"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle(f"{m.name or m.file}: delay and gain margins ({m.verdict} at the file's gains)")
    out = Path(outdir)
    out.mkdir(exist_ok=True)  # the folder named, never its parents
    from auvform.report.outputs import save_figure

    paths = save_figure(fig, out, "margins", formats, dpi=120)
    plt.close(fig)
    return paths
