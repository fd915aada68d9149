"""Figures (matplotlib, Agg): residuals per observation; protocol error distributions."""

from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hri_tools.calibration.protocol import ProtocolResult
from hri_tools.calibration.solution import Solution


def _png(fig: Figure) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return buf.getvalue()


def residuals_png(sol: Solution, labels: tuple[str, ...] | None = None,
                  title: str = "", stamps: np.ndarray | None = None) -> bytes:
    """PNG: residual components f_i (4.6) and their norm (mm) per observation (or
    against the image ``stamps``, s), rejected observations in red."""
    r = 1000.0 * np.asarray(sol.residuals)
    n = len(r)
    x = np.arange(n) if stamps is None else np.asarray(stamps, dtype=float)
    fig = Figure(figsize=(max(6.0, min(16.0, 0.12 * n + 4)), 5.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for k, (name, color) in enumerate(zip("xyz", ("tab:blue", "tab:orange", "tab:green"),
                                          strict=True)):
        ax1.plot(x, r[:, k], ".", color=color, label=f"f_{name}")
    ax1.axhline(0.0, color="0.5", lw=0.8)
    ax1.set_ylabel("residual (mm)")
    ax1.legend(loc="upper right", ncols=3, fontsize=8)
    norm = np.linalg.norm(r, axis=1)
    colors = np.where(sol.inliers, "tab:blue", "tab:red")
    if stamps is None:
        ax2.bar(x, norm, color=colors, width=0.8)
        ax2.set_xlabel("observation")
    else:
        ax2.vlines(x, 0.0, norm, colors=colors, lw=1.0)
        ax2.scatter(x, norm, c=colors, s=6)
        ax2.set_xlabel("image stamp (s)")
    ax2.set_ylabel("‖f_i‖ (mm)")
    if labels is not None and n <= 40 and stamps is None:
        ax2.set_xticks(x, labels, rotation=90, fontsize=7)
    rejected = int((~sol.inliers).sum())
    fig.suptitle(title or f"{sol.solver}: RMS {sol.rms_mm:.2f} mm over {n - rejected} inliers"
                 f", {rejected} rejected (red)")
    fig.tight_layout()
    return _png(fig)


def protocol_png(result: ProtocolResult) -> bytes:
    """PNG. Top, Fig. 4.2: position- and orientation-error norms (‖φ̂ − φ‖, as the
    dissertation) against the Newton iteration (4.9) from x0 = 0: median and
    10th-90th percentile band over the trials, the dissertation's final values at
    the last iteration, with their percentile among the trials. Bottom: box plots
    of position and geodesic rotation error per solver, the dissertation's values
    as dashed lines."""
    names = [s.solver for s in result.stats]
    fig = Figure(figsize=(9.5, 7.6))
    (ax3, ax4), (ax1, ax2) = fig.subplots(2, 2)
    ok = ~result.failed["newton"]
    pct = result.reported_percentile()
    k = np.arange(result.iterations + 1)
    for ax, curves, key, ref, unit in (
            (ax3, result.newton_position, "position", 0.032, "position error ‖p̂ − p‖ (m)"),
            (ax4, result.newton_euler, "orientation", 0.011,
             "orientation error ‖φ̂ − φ‖ (rad)")):
        v = curves[ok]
        if len(v):
            lo, med, hi = np.percentile(v, [10, 50, 90], axis=0)
            ax.fill_between(k, lo, hi, color="tab:blue", alpha=0.25, lw=0,
                            label="10th-90th percentile")
            ax.plot(k, med, color="tab:blue", lw=1.5, label="median")
        ax.plot([k[-1]], [ref], "o", color="tab:red",
                label=f"dissertation (percentile {pct[key]:.0f})")
        ax.set_yscale("log")
        ax.set_xlabel("Newton iteration k")
        ax.set_ylabel(unit)
        ax.legend(fontsize=8)
    ax3.set_title("Fig. 4.2: error against iteration (x0 = 0)", fontsize=10)
    for ax, data, ref, unit in ((ax1, result.position_errors, 0.032, "position error (m)"),
                                (ax2, result.rotation_errors, 0.011, "rotation error (rad)")):
        vals = [data[s][~result.failed[s]] for s in names]
        ax.boxplot(vals, whis=(10, 90), showfliers=False)
        ax.set_xticks(range(1, len(names) + 1), names, rotation=20, fontsize=8)
        ax.axhline(ref, ls="--", color="tab:red", lw=1, label="dissertation")
        ax.set_ylabel(unit)
        ax.legend(fontsize=8)
    fig.suptitle(f"{result.trials} trials, {result.points} points, noise ±{100 * result.noise:g}%"
                 " (whiskers: 10th-90th percentile)")
    fig.tight_layout()
    return _png(fig)
