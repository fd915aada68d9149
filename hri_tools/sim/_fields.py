"""Field checks for scenario YAML: each error names the dotted field."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.errors import short
from hri_tools.sim.errors import ScenarioError

Array = NDArray[np.float64]

#: Largest magnitude of any scenario number (m, s, Hz, ...): beyond it a value is a typo.
MAX_ABS = 1e6


def vec(value: Any, where: str, n: int = 3) -> Array:
    """``value`` as a finite float vector of length ``n``."""
    try:
        arr = np.asarray(value, dtype=float) if isinstance(value, list | tuple) else None
    except (TypeError, ValueError, OverflowError):
        arr = None
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)) \
            or np.any(np.abs(arr) > MAX_ABS):
        raise ScenarioError(f"{where}: expected a list of {n} numbers (finite, within "
                            f"±{MAX_ABS:g}), got {short(value)}")
    return arr


def num(value: Any, where: str, positive: bool = False, non_negative: bool = False) -> float:
    """``value`` as a finite float (optionally > 0 or ≥ 0)."""
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not abs(value) <= MAX_ABS:  # also nan, inf and huge integers
        raise ScenarioError(f"{where}: expected a number (finite, within ±{MAX_ABS:g}), "
                            f"got {short(value)}")
    if positive and value <= 0:
        raise ScenarioError(f"{where}: must be positive, got {short(value)}")
    if non_negative and value < 0:
        raise ScenarioError(f"{where}: must not be negative, got {short(value)}")
    return float(value)


def mapping(value: Any, where: str, allowed: set[str], required: set[str] = frozenset()
            ) -> dict[str, Any]:
    """``value`` as a mapping with only ``allowed`` keys and every ``required`` one."""
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: expected a mapping, got {short(value)}")
    extra = sorted(set(value) - allowed)
    if extra:
        known = ", ".join(sorted(allowed))
        raise ScenarioError(f"{where}.{str(extra[0])[:60]}: unknown key (known: {known})")
    missing = sorted(required - set(value))
    if missing:
        raise ScenarioError(f"{where}.{missing[0]}: missing")
    return value


def string(value: Any, where: str, choices: tuple[str, ...] | None = None) -> str:
    """``value`` as a non-empty string (one of ``choices`` if given)."""
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{where}: expected a non-empty string, got {short(value)}")
    if choices is not None and value not in choices:
        raise ScenarioError(f"{where}: {short(value)} is not one of {', '.join(choices)}")
    return value
