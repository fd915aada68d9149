"""The dissertation's field plots, regenerated: Figs. 3.2, 3.3, 3.4 and 3.6, and
Algorithm I's turn angle γ (the idea of Fig. 3.5)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hri_tools.control.direction_change import turn_angle
from hri_tools.control.ee_repulsion import repulsion_magnitude
from hri_tools.control.joint_limit_weight import limit_gradient
from hri_tools.control.link_repulsion import repulsion_gain
from hri_tools.plotting import save_png

# Figs. 3.3, 3.4 and 3.6 use these (not §3.5's) values.
K_LO_FIG, ETA_LIM_FIG, V_MAX_FIG, B_FIG = 0.001, 0.3, 2.0, 9.0


def link_force_magnitude(eta: np.ndarray, eta_lim: float, k_lo: float) -> np.ndarray:
    """‖f_LO‖ = (k_LO/η²)(1/η − 1/η_lim) for a point obstacle (‖∇η‖ = 1 in
    Cartesian space), (3.43): what Fig. 3.3 plots."""
    return np.array([repulsion_gain(float(e), eta_lim, k_lo) for e in eta])


def _fig_3_2(ax) -> None:
    th = np.linspace(0.5, 179.5, 600)
    g = np.abs(limit_gradient(np.radians(th), np.zeros(th.size), np.full(th.size, math.pi)))
    ax.semilogy(th, g)
    ax.set_xlabel("θ_i (°)")
    ax.set_ylabel("|∂H/∂θ_i|")
    ax.set_title("Fig. 3.2: |∂H/∂θ_i|, θ_min = 0°, θ_max = 180° (3.10)")


def _fig_3_3(ax) -> None:
    eta = np.linspace(0.02, 0.35, 400)
    ax.plot(eta, link_force_magnitude(eta, ETA_LIM_FIG, K_LO_FIG))
    ax.set_ylim(0, 1.5)
    ax.set_xlabel("η_LO (m)")
    ax.set_ylabel("‖f_LO‖")
    ax.set_title("Fig. 3.3: link repulsion, k_LO = 0.001, η_lim = 0.3 m")


def _fig_3_4(ax) -> None:
    d = np.linspace(0.0, 0.4, 400)
    for b in range(1, 11):
        ax.plot(d, repulsion_magnitude(d, V_MAX_FIG, ETA_LIM_FIG, float(b)), label=f"b = {b}")
    ax.set_xlabel("‖η_EO‖ (m)")
    ax.set_ylabel("v_mag (m/s)")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Fig. 3.4: v_mag (3.48), v_max = 2 m/s, ρ = 0.3 m")


def _fig_3_6(ax) -> None:
    d = np.linspace(0.02, 0.4, 400)
    ax.plot(d, link_force_magnitude(d, ETA_LIM_FIG, K_LO_FIG), label="links: ‖f_LO‖")
    ax.plot(d, repulsion_magnitude(d, V_MAX_FIG, ETA_LIM_FIG, B_FIG), label="EE: v_mag")
    ax.set_ylim(0, 3)
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("magnitude")
    ax.legend()
    ax.set_title("Fig. 3.6: k_LO = 0.001, v_max = 2 m/s, η_lim = ρ = 0.3 m, b = 9")


def _fig_gamma(ax) -> None:
    fd = np.linspace(0.0, 1.5, 300)
    for beta_deg in (0, 20, 45, 70):
        beta = math.radians(beta_deg)
        ax.plot(fd, [math.degrees(turn_angle(beta, float(x), 1.0, 9.0)) for x in fd],
                label=f"β = {beta_deg}°")
    ax.axhline(90.0, color="0.5", lw=0.8)
    ax.set_xlabel("‖ḟ_r‖ / ḟ_r,max")
    ax.set_ylabel("γ (°)")
    ax.legend()
    ax.set_title("Algorithm I: γ, c = 9 (γ = β at ḟ_r = 0, → 90° at ḟ_r,max)")


FIGURES: dict[str, tuple[str, Callable]] = {
    "fig_3_2_joint_limit_gradient": ("|∂H/∂θ| (3.10)", _fig_3_2),
    "fig_3_3_link_repulsion": ("‖f_LO‖ (3.43)", _fig_3_3),
    "fig_3_4_ee_repulsion": ("v_mag for b = 1..10 (3.48)", _fig_3_4),
    "fig_3_6_field_comparison": ("links vs EE field", _fig_3_6),
    "algorithm_i_turn_angle": ("γ of Algorithm I", _fig_gamma),
}


def plot_fields(out_dir: str | Path) -> list[Path]:
    """Write every figure of :data:`FIGURES` as ``out_dir/<name>.png``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    for name, (_, draw) in FIGURES.items():
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        draw(ax)
        ax.grid(alpha=0.3)
        paths.append(save_png(fig, out / f"{name}.png"))
    return paths
