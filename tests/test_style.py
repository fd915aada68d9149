"""Project rules that can be checked mechanically."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(ROOT)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_library_never_prints_nor_imports_cli():
    bad = []
    for path in (ROOT / "hri_tools").rglob("*.py"):
        text = path.read_text()
        for n, line in enumerate(text.splitlines(), 1):
            code = line.split("#", 1)[0]
            if re.search(r"(?<![\w.])print\(", code) or re.match(r"\s*(from|import) cli\b", code):
                bad.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not bad, "\n".join(bad)


def test_imports_follow_the_data_flow():
    """control never imports logs or sim; filtering never imports control; and so on."""
    forbidden = {
        "geometry": ("logs", "sensing", "filtering", "calibration", "control", "sim", "replay",
                     "robot"),
        "robot": ("logs", "sensing", "filtering", "calibration", "control", "sim", "replay"),
        "logs": ("sensing", "filtering", "calibration", "control", "sim", "replay"),
        "sensing": ("filtering", "calibration", "control", "sim", "replay"),
        "filtering": ("calibration", "control", "sim", "replay"),
        "calibration": ("filtering", "control", "sim", "replay"),
        "control": ("logs", "sim", "replay", "calibration"),
        "sim": ("replay", "control", "calibration", "filtering"),
    }
    bad = []
    for pkg, banned in forbidden.items():
        for path in (ROOT / "hri_tools" / pkg).rglob("*.py"):
            for line in path.read_text().splitlines():
                m = re.match(r"\s*(?:from|import) hri_tools\.(\w+)", line)
                if m and m.group(1) in banned:
                    bad.append(f"{path.relative_to(ROOT)}: {line.strip()}")
    assert not bad, "\n".join(bad)
