"""Docs that are generated must be current."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_api_md_is_current():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "api_doc.py"), "--check"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, "docs/api.md is stale: run .venv/bin/python scripts/api_doc.py"
