"""Field checks for scenario YAML: each error names the dotted field."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.sim.errors import ScenarioError

Array = NDArray[np.float64]


def vec(value: Any, where: str, n: int = 3) -> Array:
    """``value`` as a finite float vector of length ``n``."""
    arr = np.asarray(value, dtype=float) if isinstance(value, list | tuple) else None
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ScenarioError(f"{where}: expected a list of {n} numbers, got {value!r}")
    return arr


def num(value: Any, where: str, positive: bool = False, non_negative: bool = False) -> float:
    """``value`` as a finite float (optionally > 0 or ≥ 0)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise ScenarioError(f"{where}: expected a number, got {value!r}")
    if positive and value <= 0:
        raise ScenarioError(f"{where}: must be positive, got {value!r}")
    if non_negative and value < 0:
        raise ScenarioError(f"{where}: must not be negative, got {value!r}")
    return float(value)


def mapping(value: Any, where: str, allowed: set[str], required: set[str] = frozenset()
            ) -> dict[str, Any]:
    """``value`` as a mapping with only ``allowed`` keys and every ``required`` one."""
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: expected a mapping, got {value!r}")
    extra = sorted(set(value) - allowed)
    if extra:
        known = ", ".join(sorted(allowed))
        raise ScenarioError(f"{where}.{extra[0]}: unknown key (known: {known})")
    missing = sorted(required - set(value))
    if missing:
        raise ScenarioError(f"{where}.{missing[0]}: missing")
    return value


def string(value: Any, where: str, choices: tuple[str, ...] | None = None) -> str:
    """``value`` as a non-empty string (one of ``choices`` if given)."""
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{where}: expected a non-empty string, got {value!r}")
    if choices is not None and value not in choices:
        raise ScenarioError(f"{where}: {value!r} is not one of {', '.join(choices)}")
    return value
