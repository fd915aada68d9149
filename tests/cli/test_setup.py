"""The README's two commands, scripts/setup.sh's options and .ci/run."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _readme_commands() -> list[str]:
    blocks = re.findall(r"```bash\n(.*?)\n```", (ROOT / "README.md").read_text(), re.S)
    return [b.strip() for b in blocks if b.strip().startswith("bash scripts/setup.sh")]


def test_readme_main_job_installs_runtime_only_and_tests_add_dev_extras():
    main_job, tests = _readme_commands()[:2]
    assert main_job.startswith("bash scripts/setup.sh && .venv/bin/hri replay ")
    assert tests == "bash scripts/setup.sh --dev && .venv/bin/python -m pytest -q"


def test_ci_runs_exactly_the_readme_test_command():
    lines = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines()
             if ln.strip() and not ln.startswith("#") and not ln.startswith(("set ", "cd "))]
    assert lines == [_readme_commands()[1]]


def test_setup_options():
    r = subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh"), "--help"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and "--dev" in r.stdout
    r = subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh"), "--prod"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "unknown option: --prod" in r.stderr


def test_distribution_name_and_runtime_dependencies():
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["name"] == "hri-tools"
    assert project["scripts"] == {"hri": "cli.main:main"}
    runtime = {re.split(r"[<>=\[]", d)[0] for d in project["dependencies"]}
    assert {"trimesh", "dask", "numba", "click"} <= runtime
    assert not runtime & {"pytest", "ruff", "pin", "pin-pink", "daqp"}
