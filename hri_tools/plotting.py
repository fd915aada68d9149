"""Saving matplotlib figures: PNG, SVG or PDF, atomically, with no timestamp or
software tag in the file, so that the same figure gives the same bytes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hri_tools.atomic import atomic_path
from hri_tools.errors import InputError

#: The formats a figure can be written in (``--figure-format``).
FORMATS = ("png", "svg", "pdf")

#: PNG resolution (dots per inch): a 7 in wide figure is 1400 px, sharp in print
#: at a column's width and small on disk; SVG and PDF are vector formats.
PNG_DPI = 200

#: zlib level of the PNG files: 3 encodes in about 60 % of the time of PIL's default 6,
#: for files about 12 % larger (the same pixels).
PNG_COMPRESS_LEVEL = 3

#: Per-format metadata that would otherwise carry the date or matplotlib's version.
_METADATA: dict[str, dict[str, None]] = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}

#: rcParams that make the vector formats reproducible (SVG ids from a fixed salt)
#: and their text editable (PDF TrueType fonts, not Type 3).
_RC = {"svg.hashsalt": "hri", "svg.fonttype": "path", "pdf.fonttype": 42}


class FigureFormatError(InputError):
    """A figure format not in :data:`FORMATS`."""

    def __init__(self, fmt: str) -> None:
        self.field = "figure_format"
        super().__init__(f"--figure-format: {fmt!r} is not one of {', '.join(FORMATS)}")


def check_format(fmt: str) -> str:
    """``fmt`` if it is one of :data:`FORMATS`, else :class:`FigureFormatError`."""
    if fmt not in FORMATS:
        raise FigureFormatError(fmt)
    return fmt


def save_figure(fig: Any, path: str | Path, *, fmt: str | None = None,
                dpi: int = PNG_DPI, tight: bool = False) -> Path:
    """Write ``fig`` to ``path`` (atomic) and close it (a pyplot figure).

    ``fmt``: one of :data:`FORMATS` (default: ``path``'s suffix); ``dpi``: PNG
    resolution in dots per inch (vector formats ignore it); ``tight``: apply
    matplotlib's tight layout first (it draws the figure once more to measure it),
    else the figure keeps its own layout (constrained or fixed margins)."""
    import matplotlib

    path = Path(path)
    fmt = check_format(fmt if fmt is not None else path.suffix.lstrip("."))
    try:
        with matplotlib.rc_context(_RC):
            if tight:
                fig.tight_layout()
            with atomic_path(path, suffix=f".{fmt}") as tmp:
                extra = {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} \
                    if fmt == "png" else {}
                fig.savefig(tmp, dpi=dpi, format=fmt, metadata=_METADATA[fmt], **extra)
    finally:
        if getattr(fig.canvas, "manager", None) is not None:  # a pyplot figure
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path


def save_png(fig: Any, path: str | Path, dpi: int = 100, *, tight: bool = True) -> Path:
    """Lay out ``fig`` (``tight``: matplotlib's tight layout), write it to ``path``
    (PNG at ``dpi`` dots per inch, atomic) and close it."""
    return save_figure(fig, path, fmt="png", dpi=dpi, tight=tight)
