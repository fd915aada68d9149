"""Project rules that can be checked mechanically."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
def test_ruff_clean():
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(ROOT)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def _imports(path: Path, package: str | None = None) -> Iterator[tuple[int, str]]:
    """``(line, module)`` for every import in ``path``: ``import a.b``, ``from a import
    b`` (as ``a`` and ``a.b``, b may be a submodule), ``from .x import y`` resolved
    against ``package`` (default: the path's own)."""
    if package is None:
        package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            yield node.lineno, base
            for a in node.names:
                yield node.lineno, f"{base}.{a.name}"


def test_imports_are_parsed_with_every_spelling(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import hri_tools.logs\nfrom hri_tools import sim as s\n"
                     "def f():\n    from . import replay\n    import cli.main\n")
    found = {m for _, m in _imports(probe, "hri_tools")}
    assert {"hri_tools.logs", "hri_tools.sim", "hri_tools.replay", "cli.main"} <= found


def test_library_never_prints_nor_imports_cli():
    bad = []
    for path in (ROOT / "hri_tools").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                    and node.func.id == "print":
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: print(")
        for n, module in _imports(path):
            if module == "cli" or module.startswith("cli."):
                bad.append(f"{path.relative_to(ROOT)}:{n}: imports {module}")
    assert not bad, "\n".join(bad)


def test_imports_follow_the_data_flow():
    """control never imports logs or sim; filtering reads logs only through frames;
    and so on."""
    forbidden = {
        "geometry": ("logs", "sensing", "filtering", "calibration", "control", "sim", "replay",
                     "robot", "frames"),
        "robot": ("logs", "sensing", "filtering", "calibration", "control", "sim", "replay",
                  "frames"),
        "logs": ("sensing", "filtering", "calibration", "control", "sim", "replay", "frames"),
        "sensing": ("filtering", "calibration", "control", "sim", "replay", "frames"),
        # frames: between logs/robot/geometry/sensing and filtering/calibration/replay
        "frames": ("filtering", "calibration", "control", "sim", "replay"),
        "filtering": ("logs", "calibration", "control", "sim", "replay"),
        # calibration reads its images and targets with hri_tools.logs (docs/frames.md)
        "calibration": ("filtering", "control", "sim", "replay"),
        "control": ("logs", "sim", "replay", "calibration", "frames"),
        "sim": ("replay", "control", "calibration", "filtering"),
    }
    # view (the live view) sits above replay: nothing below it imports it
    for pkg in ("geometry", "robot", "logs", "sensing", "frames", "filtering", "calibration",
                "control", "sim", "replay"):
        forbidden[pkg] = (*forbidden.get(pkg, ()), "view")
    bad = []
    for pkg, banned in forbidden.items():
        for path in (ROOT / "hri_tools" / pkg).rglob("*.py"):
            for n, module in _imports(path):
                m = re.match(r"hri_tools\.(\w+)", module)
                if m and m.group(1) in banned:
                    bad.append(f"{path.relative_to(ROOT)}:{n}: {module}")
    assert not bad, "\n".join(sorted(set(bad)))
