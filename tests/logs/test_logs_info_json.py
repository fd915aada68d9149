"""``hri info --json``: no JSON inside strings. A metadata value that is a JSON object
or array (task, obstacles ...) comes decoded under ``metadata_decoded``; every other
value stays the text it is under ``metadata``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from hri_tools.logs import LogWriter
from hri_tools.logs.info import log_info, split_json_metadata

TASK = {"type": "circle", "control": "pose", "circle": {"radius": 0.1}}
OBSTACLES = ["operator", "ball"]


def _strings(x: Any) -> list[str]:
    if isinstance(x, str):
        return [x]
    if isinstance(x, dict):
        return [s for v in x.values() for s in _strings(v)]
    if isinstance(x, list):
        return [s for v in x for s in _strings(v)]
    return []


def _log(path: Path) -> Path:
    meta = {"source": "sim", "task": json.dumps(TASK), "obstacles": json.dumps(OBSTACLES),
            "seed": "0", "avoidance": "true", "note": "[not json", "chain": "arm_left"}
    with LogWriter(path, meta) as w:
        w.write_depth(0, np.zeros((3, 4), np.uint16))
    return path


def test_info_json_decodes_json_metadata(hri_cli, tmp_path):
    path = _log(tmp_path / "m.mcap")
    code, out, err = hri_cli("info", path, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["metadata_decoded"]["hri"] == {"task": TASK, "obstacles": OBSTACLES}
    hri = data["metadata"]["hri"]
    assert "task" not in hri and "obstacles" not in hri
    assert hri["seed"] == "0" and hri["avoidance"] == "true"  # scalars stay texts
    assert hri["note"] == "[not json" and hri["chain"] == "arm_left"
    for s in _strings(data):  # no string anywhere holds a JSON object or array
        try:
            v = json.loads(s)
        except ValueError:
            continue
        assert not isinstance(v, (dict, list)), s


def test_the_library_keeps_the_raw_texts(tmp_path):
    info = log_info(_log(tmp_path / "m.mcap"))
    assert json.loads(info.metadata["hri"]["task"]) == TASK  # LogInfo itself: as logged
    raw, decoded = split_json_metadata({"a": {"x": "{}", "y": " [1] ", "z": "1"}, "b": {}})
    assert raw == {"a": {"z": "1"}, "b": {}} and decoded == {"a": {"x": {}, "y": [1]}}
