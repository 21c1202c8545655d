"""Figures of a guided REMUS run: references against the vehicles, and the real actuators."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from auvform.simulate import SimulationResult

__all__ = ["plot_guidance"]


def plot_guidance(
    r: SimulationResult,
    outdir: str | Path,
    title: str = "",
    formats: tuple[str, ...] = ("png", "svg"),
) -> list[Path]:
    """``guidance.png``: commanded speed, course and vertical rate against the vehicles' (run 0),
    and ``remus-actuators.png``: propeller, stern planes and rudder with their limits."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(exist_ok=True)  # the folder named, never its parents
    from auvform.report.outputs import save_figure

    L = r.meta["_log0"]  # (K, n, 9)
    t = r.t[: L.shape[0]]
    n = L.shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    paths: list[Path] = []
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    rows = (
        (0, 1, 1.0, "speed (m/s)"),
        (2, 3, 180 / math.pi, "course (deg)"),
        (4, 5, -1.0, "climb rate (m/s)"),
    )
    for ax, (jd, ja, sc, lab) in zip(axes[:3], rows):
        for i in range(n):
            c = colors[i % len(colors)]
            ref, act = L[:, i, jd] * sc, L[:, i, ja] * sc
            if jd == 2:
                ref, act = np.unwrap(L[:, i, jd]) * sc, np.unwrap(L[:, i, ja]) * sc
            ax.plot(t, ref, color=c, lw=0.8, ls="--")
            ax.plot(t, act, color=c, lw=0.9, label=f"AUV{i + 1}")
        ax.set_ylabel(lab)
    axes[0].set_title("dashed: reference from the consensus controller; solid: vehicle", fontsize=9)
    axes[0].legend(loc="upper right", fontsize=7, ncol=4)
    for i in range(n):
        axes[3].plot(r.t, r.follower_error[:, i], color=colors[i % len(colors)], lw=0.9)
    axes[3].set_ylabel("formation error (m)")
    axes[3].set_yscale("log")
    axes[3].set_xlabel("t (s)")
    fig.suptitle(f"{title} REMUS 100 ({r.meta['params']}): guidance references vs vehicles".strip())
    paths += save_figure(fig, out, "guidance", formats, dpi=110, bbox_inches="tight")
    plt.close(fig)
    act = r.meta["actuators"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for ax, j, name in zip(axes, (6, 7, 8), ("n", "delta_s", "delta_r")):
        info = act[name]
        sc = 1.0 if name == "n" else 180 / math.pi
        for i in range(n):
            ax.plot(t, L[:, i, j] * sc, color=colors[i % len(colors)], lw=0.8)
        for sgn in (1, -1):
            ax.axhline(sgn * info["limit"], color="red", lw=1, ls="--")
        ax.set_ylabel(f"{name} ({info['unit']})")
        ax.set_title(
            f"{name}: limit ±{info['limit']:.4g} {info['unit']}, commanded at the limit "
            f"{100 * info['saturated_fraction']:.1f} % of the samples (real actuator)",
            fontsize=9,
        )
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{title} REMUS 100 ({r.meta['params']}): real actuators".strip())
    paths += save_figure(fig, out, "remus-actuators", formats, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return paths
