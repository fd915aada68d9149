"""Saving matplotlib figures: PNG, atomically, with no timestamp or software tag in
the file, so the same figure gives the same bytes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hri_tools.atomic import atomic_path


def save_png(fig: Any, path: str | Path, dpi: int = 100, *, tight: bool = True) -> Path:
    """Lay out ``fig`` (``tight``: matplotlib's tight layout, which draws the figure
    once more to measure it; otherwise the figure's own margins), write it to
    ``path`` (PNG, atomic) and close it."""
    import matplotlib.pyplot as plt

    if tight:
        fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", metadata={"Software": None})
    plt.close(fig)
    return Path(path)
