"""A figure of fitted shapes: the robot at q = 0, its surface samples and cylinders."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hri_tools.robot.collision import link_geometry, link_mesh
from hri_tools.robot.model import RobotModel
from hri_tools.robot.shape_fit import Cylinder, RobotFit


def _cylinder_lines(c: Cylinder, T: np.ndarray, n: int = 24) -> list[np.ndarray]:
    d = c.b - c.a
    u = d / max(float(np.linalg.norm(d)), 1e-12)
    helper = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    phi = np.linspace(0, 2 * np.pi, n + 1)
    ring = c.radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    lines = [c.a + ring, c.b + ring]
    lines += [np.stack([c.a + ring[k], c.b + ring[k]]) for k in range(0, n, n // 4)]
    return [line @ T[:3, :3].T + T[:3, 3] for line in lines]


def plot_fit(fit: RobotFit, model: RobotModel, path: str | Path, *, seed: int = 0) -> Path:
    """Write a PNG (three views, root frame, m) of the robot at q = 0: 2 000 surface
    samples per link (grey) and the fitted cylinders (one colour per link)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import trimesh

    from hri_tools.plotting import save_png

    poses = model.link_poses(np.zeros(model.n))
    geometry = link_geometry(fit.urdf)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.5))
    views = (("x", "z", 0, 2), ("y", "z", 1, 2), ("x", "y", 0, 1))
    colours = plt.get_cmap("tab10")
    for k, lf in enumerate(fit.links):
        T = poses[lf.link]
        pts, _ = trimesh.sample.sample_surface(link_mesh(geometry[lf.link]), 2000, seed=seed)
        world = np.asarray(pts) @ T[:3, :3].T + T[:3, 3]
        for ax, (_, _, i, j) in zip(axes, views, strict=True):
            ax.scatter(world[:, i], world[:, j], s=0.3, c="0.6", linewidths=0)
            for c in lf.cylinders:
                for line in _cylinder_lines(c, T):
                    ax.plot(line[:, i], line[:, j], lw=0.7, color=colours(k % 10))
    for ax, (a, b, _, _) in zip(axes, views, strict=True):
        ax.set_xlabel(f"{a} (m)")
        ax.set_ylabel(f"{b} (m)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{model.name}: fitted segments at q = 0 (grey: geometry samples)")
    return save_png(fig, path)
