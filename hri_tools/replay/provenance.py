"""What a replay's outputs record about how they were made."""

from __future__ import annotations

import platform


def versions() -> dict[str, str]:
    """Versions that can change a replay's numbers (recorded in every output)."""
    import numpy
    import pybullet

    from hri_tools import __version__

    return {"hri": __version__, "python": platform.python_version(),
            "numpy": numpy.__version__, "pybullet": str(pybullet.getAPIVersion())}
