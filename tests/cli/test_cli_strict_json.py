"""Every ``--json`` output is strict JSON (RFC 8259): no NaN or Infinity (issue 13)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cli.common import strict

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def _strict_loads(text: str):  # type: ignore[no-untyped-def]
    def refuse(name: str) -> None:
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_strict_replaces_every_non_finite_float():
    data = {"a": float("nan"), "b": [1.0, float("inf"), (-math.inf, 2)],
            "c": np.float64("nan"), "d": np.array([1.0, np.nan]), "e": "NaN", "f": 3}
    assert strict(data) == {"a": None, "b": [1.0, None, [None, 2]], "c": None,
                            "d": [1.0, None], "e": "NaN", "f": 3}


@pytest.mark.parametrize("args", [
    # the case of the issue: a rate without denominator was NaN
    ("filter", str(FIXTURES / "static_obstacles.mcap"), "--max-frames", "5", "--json"),
    ("info", str(FIXTURES / "static_obstacles.mcap"), "--json"),
    ("doctor", str(FIXTURES / "exp1_closed_loop.mcap"), "--json"),
    ("robot", "show", "--json"),
    ("config", "show", "--json"),
])
def test_json_output_parses_strictly(hri_cli, args):  # type: ignore[no-untyped-def]
    code, out, err = hri_cli(*args)
    assert code == 0, err
    _strict_loads(out)


def test_an_undefined_rate_is_null_with_its_reason(hri_cli):  # type: ignore[no-untyped-def]
    code, out, err = hri_cli("filter", str(FIXTURES / "static_obstacles.mcap"),
                             "--max-frames", "5", "--json")
    assert code == 0, err
    acc = _strict_loads(out)["accuracy"]
    assert acc["false_removal_rate_near"] is None  # no obstacle near the robot here
    for name, value in acc.items():
        if value is None:
            assert acc[f"{name}_null_reason"], name
