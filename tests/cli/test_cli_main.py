"""The console script's front door: the lazy command group, start-up imports, shell
completion, ``python -m hri_tools`` and the compile notice."""

from __future__ import annotations

import ast
import importlib
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import click
import pytest

from cli import main as cli_main

ROOT = Path(__file__).resolve().parents[2]
#: Modules a start-up must not import (each costs 0.3-3 s here).
HEAVY = ("numba", "scipy", "matplotlib", "open3d", "pybullet", "dask", "mcap", "rosbags")
PACKAGES = ("calibration", "control", "filtering", "geometry", "logs", "replay", "robot",
            "sensing", "sim")


def _python(code: str, *, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, env={**os.environ, **(env or {})})


def _heavy_after(statement: str, env: dict[str, str] | None = None) -> list[str]:
    """The heavy modules loaded by a fresh interpreter after ``statement``."""
    code = (f"import sys\n{statement}\n"
            f"print('HEAVY', [m for m in {HEAVY!r} if m in sys.modules])")
    r = _python(code, env=env)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("HEAVY")]
    assert line, r.stdout + r.stderr
    return ast.literal_eval(line[-1][len("HEAVY "):])  # a list literal printed above


def _first_paragraph(text: str | None) -> str:
    return " ".join((text or "").split("\n\n")[0].split())


def test_every_registered_command_loads_with_its_own_help():
    ctx = click.Context(cli_main.hri)
    for name, entry in cli_main.COMMANDS.items():
        command = cli_main.load_command(name)
        assert command.name == name
        assert " ".join(entry.help.split()) == _first_paragraph(command.help), name
    assert cli_main.hri.get_command(ctx, "no-such-command") is None


def test_every_command_defined_in_cli_is_registered():
    """cli.main.COMMANDS is the one list: a top-level command (not a group's
    subcommand) defined in a cli module and missing from it would be unreachable."""
    defined: set[click.Command] = set()
    sub: set[click.Command] = set()
    for path in sorted((ROOT / "cli").glob("*.py")):
        module = importlib.import_module(f"cli.{path.stem}")
        for obj in vars(module).values():
            if isinstance(obj, click.Command) and obj is not cli_main.hri:
                defined.add(obj)
                if isinstance(obj, click.Group):
                    sub.update(obj.commands.values())
    registered = {cli_main.load_command(name) for name in cli_main.COMMANDS}
    assert sorted(c.name or "" for c in defined - sub) == sorted(c.name or ""
                                                                   for c in registered)
    assert defined - sub == registered


def test_help_lists_every_command_without_importing_the_library():
    r = subprocess.run([sys.executable, "-m", "cli.main", "--help"], capture_output=True,
                       text=True, timeout=60, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    for name in cli_main.COMMANDS:
        assert f"  {name} " in r.stdout
    stmt = ("from click.testing import CliRunner\nfrom cli.main import hri\n"
            "assert CliRunner().invoke(hri, ['--help']).exit_code == 0\n"
            "assert CliRunner().invoke(hri, ['--version']).exit_code == 0")
    assert _heavy_after(stmt) == []


def test_version_from_the_console_script_and_python_m():
    from hri_tools import __version__

    assert __version__ != "0.0.0+unknown"  # installed under its distribution name
    for argv in ([str(Path(sys.executable).with_name("hri")), "--version"],
                 [sys.executable, "-m", "hri_tools", "--version"]):
        r = subprocess.run(argv, capture_output=True, text=True, timeout=60, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == f"hri {__version__}"


def test_completion_of_command_names_imports_no_library():
    env = {"_HRI_COMPLETE": "bash_complete", "COMP_WORDS": "hri re", "COMP_CWORD": "1"}
    stmt = ("from cli.main import hri\ntry:\n    hri.main(prog_name='hri')\n"
            "except SystemExit:\n    pass")
    r = _python(stmt, env=env)
    assert r.returncode == 0, r.stderr
    assert "plain,replay" in r.stdout and "plain,record" in r.stdout
    assert "plain,info" not in r.stdout
    assert _heavy_after(stmt, env) == []


def test_command_modules_import_no_heavy_library():
    """One interpreter imports the command modules in turn, checking after each."""
    modules = sorted({e.module for e in cli_main.COMMANDS.values()})
    code = (f"import importlib, sys\nfor m in {modules!r}:\n"
            f"    importlib.import_module(m)\n"
            f"    print('HEAVY', m, [h for h in {HEAVY!r} if h in sys.modules])")
    r = _python(code)
    assert r.returncode == 0, r.stderr
    rows = [ln.split(" ", 2)[1:] for ln in r.stdout.splitlines() if ln.startswith("HEAVY ")]
    assert [m for m, _ in rows] == modules
    assert {m: ast.literal_eval(h) for m, h in rows} == {m: [] for m in modules}


def test_package_inits_import_nothing_heavy():
    stmt = "\n".join(f"import hri_tools.{p}" for p in PACKAGES)
    assert _heavy_after(stmt) == []


def _submodules(package) -> set[str]:
    return {p.stem for p in Path(package.__file__).parent.iterdir()
            if (p.suffix == ".py" and p.stem != "__init__")
            or (p / "__init__.py").is_file()}


@pytest.mark.parametrize("name", PACKAGES)
def test_every_lazy_export_is_the_object_of_its_module(name):
    """A name that equals a submodule's would become the submodule once that is
    imported (Python sets the package attribute): no export may collide."""
    package = importlib.import_module(f"hri_tools.{name}")
    exports = package._EXPORTS
    submodules = _submodules(package)
    assert {n for n, where in exports.items() if where != "." and n in submodules} == set()
    for n, where in exports.items():
        if where == ".":
            assert getattr(package, n) is importlib.import_module(f"{package.__name__}.{n}")
            continue
        target = where if where.startswith("hri_tools.") else f"{package.__name__}.{where}"
        assert getattr(package, n) is getattr(importlib.import_module(target), n), n
    assert set(package.__all__) == set(exports) <= set(dir(package))
    with pytest.raises(AttributeError):
        package.no_such_name  # noqa: B018


def test_option_choices_spelled_out_in_the_cli_match_the_library():
    from cli import calibrate, filter, replay
    from hri_tools.calibration import protocol, solvers
    from hri_tools.filtering.shapes import METHODS
    from hri_tools.logs import schemas
    from hri_tools.replay.report import COMPARE
    from hri_tools.replay.tasks import TASKS

    assert replay.COMPARE == COMPARE and replay.TASKS == TASKS
    assert filter.METHODS_SHOWN == METHODS
    assert (calibrate.PROTOCOL, calibrate.PROTOCOL_POINTS, calibrate.PROTOCOL_NOISE,
            calibrate.PROTOCOL_ITERATIONS) == (protocol.NAME, protocol.POINTS,
                                               protocol.NOISE, protocol.ITERATIONS)
    assert tuple(solvers.SOLVER_NAMES) == calibrate.SOLVER_NAMES
    assert (calibrate.RGB_TOPIC, calibrate.TARGET_TOPIC) == (schemas.RGB_TOPIC,
                                                             schemas.TARGET_TOPIC)


def test_compile_notice_says_so_once_when_numba_compiles():
    """A fresh (uncached) kernel compiles twice: one line, no matter how many."""
    code = """
import io
from rich.console import Console
from cli.compiling import MESSAGE, compile_notice
buf = io.StringIO()
console = Console(file=buf, force_terminal=False)
with compile_notice(console):
    import numba
    f = numba.njit(lambda x: x + 1)
    f(1); f(1.5)
print(buf.getvalue().count(MESSAGE))
buf2 = io.StringIO()
with compile_notice(Console(file=buf2)):
    f(2)
print(buf2.getvalue().count(MESSAGE))
class Closed(io.StringIO):  # stderr on a broken pipe
    def write(self, s):
        raise BrokenPipeError(32, "Broken pipe")
with compile_notice(Console(file=Closed())):
    print(f(2.5j))  # compiles: the notice fails quietly, the kernel still runs
"""
    r = _python(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["1", "0", "(1+2.5j)"]
    assert "Traceback" not in r.stderr


def test_info_json_in_a_subprocess(tmp_path):
    """The one real subprocess run of ``hri info`` (the others run in-process)."""
    log = ROOT / "fixtures" / "static_obstacles.mcap"
    r = subprocess.run([sys.executable, "-m", "cli.main", "info", str(log), "--json"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["path"].endswith("static_obstacles.mcap")


@pytest.mark.parametrize(("args", "code", "expect"), [
    (["control", "status-codes", "--json"], 0, "singular_stop"),
    (["filter", "missing.mcap", "--method", "spheres"], 2, "missing.mcap"),
    (["doctor", "fixtures/static_obstacles.mcap", "--json"], 0, '"checks"'),
    (["convert", "missing.bag", "out.mcap"], 2, "missing.bag"),
])
def test_console_script_runs_the_commands_without_a_subprocess_test_elsewhere(
        args, code, expect, tmp_path):
    """The real console script, once per command not run as a subprocess elsewhere."""
    argv = [a if not a.startswith("fixtures/") else str(ROOT / a) for a in args]
    r = subprocess.run([str(Path(sys.executable).with_name("hri")), *argv],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == code, r.stderr
    assert expect in (r.stdout if code == 0 else r.stderr)
    assert "Traceback" not in r.stderr


def test_the_in_process_runner_leaves_the_signal_handlers_as_they_were(hri_cli):
    """tests/conftest.py's ``hri_cli`` takes the in-process path of cli.common.run,
    which restores SIGINT and SIGTERM (the console-script path ignores them after
    the command, which would leave the rest of the session deaf to Ctrl-C)."""
    signals = (signal.SIGINT, signal.SIGTERM)
    # start from the handlers of an interactive session, whatever this one inherited (a
    # background job, as some CI shells start it, begins with SIGINT ignored)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    before = {s: signal.getsignal(s) for s in signals}
    code, out, _ = hri_cli("--version")
    assert code == 0 and out.startswith("hri ")
    code, _, err = hri_cli("no-such-command")
    assert code == 2 and "no-such-command" in err
    assert {s: signal.getsignal(s) for s in signals} == before
