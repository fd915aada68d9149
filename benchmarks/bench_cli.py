"""The command line: start-up per command, the first run after set-up, and the README's
main job and a 60 s log end to end against their replay loops.

Usage: .venv/bin/python benchmarks/bench_cli.py [--smoke] [--repeat N] [--end-to-end-only]
       [--seconds S]

Start-up: each command line runs ``--repeat`` times (default 5) as a fresh process
(the console script ``.venv/bin/hri``); the fastest wall time is reported (as
``timeit`` does: on a shared machine the slower runs measure the other jobs) with
its ratio to the peer, ``python -c "import click"`` measured the same way.

First run: on an empty kernel cache (``NUMBA_CACHE_DIR`` in a temporary folder), the
replay step of the warm-up (``python -m cli.warmup --step replay``, what
scripts/setup.sh runs), then the main job (``hri replay fixtures/exp1_closed_loop.mcap
--compare -o DIR``) twice, each a fresh process, with the kernels each compiled
(numba's compile event, :func:`cli.compiling.compiles_recorded`).

End to end (the README's main job): ``hri replay fixtures/exp1_closed_loop.mcap
--compare -o DIR`` (a fresh process, every output) against its two replay loops
(``replay_log`` with and without avoidance, the command's options) run in-process after
a first call that loads the compiled kernels, and the loops without the ground-truth
distances; the command again with nothing forked (``HRI_FORK=0``: the second run and the
figures in the command itself; what the forked children save), without the figures, and
without any file but ``metrics.json`` (what the outputs cost). A long log: ``exp3``
recorded in closed loop for ``--seconds`` (default 60) into a temporary folder (no RGB,
no labels, as benchmarks/bench_replay.py records it), then ``hri replay LOG -o DIR`` (a
fresh process, every output; again with ``HRI_FORK=0``, and with no output but
``metrics.json``) against its loop
(``replay_log`` of the log with the command's options, in-process, after a first call on
the same log that loads the kernels). The loop is what the replay must do whatever it
writes; the command adds start-up, imports, loading the kernels, keeping the clouds and
the outputs. Each command row also gives the loop's time as the command reports it (its
``--json`` ``loop_s``: its replay loops, clouds kept). Runs are interleaved (loops, then
each command line, ``--repeat`` times) so that a load change on the shared machine moves
every row alike; the fastest of each is kept.
``--end-to-end-only``: these tables alone. ``--smoke``: one run each of every
function of this script (the rows that differ only in a command line's arguments or
environment are left out): the first 0.3 s of the fixture, a 0.3 s recording
(``SMOKE_END``, ``SMOKE_SECONDS``; replayed without figures and replay.mcap: the main
job writes them), the start-up rows that the test reads, the main job's whole command
only, no first runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HRI = str(Path(sys.executable).with_name("hri"))
LOG = ROOT / "fixtures" / "exp1_closed_loop.mcap"
INFO_LOG = ROOT / "fixtures" / "static_obstacles.mcap"

def _child_cpu() -> float:
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def run_timed(argv: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """(wall s, CPU s) of one fresh process (it must succeed); the CPU time (user +
    system) moves less than the wall time when other jobs share the cores."""
    c0, t0 = _child_cpu(), time.perf_counter()
    r = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, timeout=900,
                       env={**os.environ, **(env or {})})
    dt, dc = time.perf_counter() - t0, _child_cpu() - c0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(argv)}: exit {r.returncode}\n{r.stderr}")
    return dt, dc


def wall(argv: list[str], env: dict[str, str] | None = None) -> float:
    """Wall seconds of one fresh process (it must succeed)."""
    return run_timed(argv, env)[0]


def fastest(argv: list[str], repeat: int, env: dict[str, str] | None = None
            ) -> tuple[float, float]:
    """The fastest (wall, CPU) of ``repeat`` runs (by wall time)."""
    return min(run_timed(argv, env) for _ in range(repeat))


def startup(repeat: int, smoke: bool) -> list[tuple[str, tuple[float, float]]]:
    complete = {"_HRI_COMPLETE": "bash_complete", "COMP_WORDS": "hri re", "COMP_CWORD": "1"}
    complete_opt = {"_HRI_COMPLETE": "bash_complete", "COMP_WORDS": "hri replay --",
                    "COMP_CWORD": "2"}
    cases: list[tuple[str, list[str], dict[str, str] | None]] = [
        ('python -c "pass"', [sys.executable, "-c", "pass"], None),
        ('python -c "import click" (peer)', [sys.executable, "-c", "import click"], None),
        ("hri --version", [HRI, "--version"], None),
        ("hri --help", [HRI, "--help"], None),
        ("TAB: hri re<TAB>", [HRI], complete),
        ("TAB: hri replay --<TAB>", [HRI], complete_opt),
        ("python -m hri_tools --version", [sys.executable, "-m", "hri_tools", "--version"],
         None),
        ("hri info fixtures/static_obstacles.mcap", [HRI, "info", str(INFO_LOG)], None),
    ]
    from cli.main import COMMANDS

    if smoke:  # one command line of each kind
        cases = [c for c in cases if c[0] in SMOKE_STARTUP]
    else:
        cases += [(f"hri {name} --help", [HRI, name, "--help"], None) for name in COMMANDS]
    return [(label, fastest(argv, repeat, env)) for label, argv, env in cases]


#: The start-up rows of ``--smoke``: the peer, the group, completion and a command.
SMOKE_STARTUP = ('python -c "import click" (peer)', "hri --version", "TAB: hri re<TAB>",
                 "hri info fixtures/static_obstacles.mcap")


def first_runs(out: Path, smoke: bool) -> list[tuple[str, float, int]]:
    """The replay warm-up, then the main job twice, each a fresh process on one fresh
    kernel cache (``NUMBA_CACHE_DIR``, empty at the start: the cache of a new
    set-up): (label, wall s, kernels compiled); ``smoke``: none (tests/cli/test_warmup.py
    checks the warm-up)."""
    if smoke:
        return []
    env = {"NUMBA_CACHE_DIR": str(out / "numba-cache")}
    probes = [("python -m cli.warmup --step replay (empty cache)",
               ["warmup", "--step", "replay"])]
    probes += [(label, ["replay", str(LOG), "--compare", "-o", str(out / f"first{k}")])
               for k, label in enumerate(("main job, first run after set-up",
                                          "main job, second run"))]
    rows = []
    for label, args in probes:
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "cli.compiling", *args], capture_output=True,
                           text=True, cwd=ROOT, timeout=1800, env={**os.environ, **env})
        dt = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(r.stderr)
        got = json.loads(r.stdout.strip().splitlines()[-1])
        if got["code"] != 0:
            raise SystemExit(f"{label}: exit {got['code']}\n{r.stderr}")
        rows.append((label, dt, len(got["compiled"])))
    return rows


#: ``--smoke``: the main job on the first SMOKE_END s of the fixture, the long log
#: recorded for SMOKE_SECONDS s (every code path once; the fixed costs dominate).
SMOKE_END, SMOKE_SECONDS = 0.3, 0.3

#: The main job's command lines: label, extra arguments, environment beyond ours.
COMMANDS: tuple[tuple[str, tuple[str, ...], dict[str, str] | None], ...] = (
    ("hri replay ... --compare -o DIR (whole command)", (), None),
    ("the same, nothing forked (HRI_FORK=0)", (), {"HRI_FORK": "0"}),
    ("the same, --no-figures", ("--no-figures",), None),
    ("the same, --no-figures --no-mcap", ("--no-figures", "--no-mcap"), None))
LONG_LOOP = "its replay loop, in-process (peer)"
LONG_COMMAND = "hri replay LOG -o DIR (whole command)"
LONG_SERIAL = "the same, nothing forked (HRI_FORK=0)"
LONG_BARE = "the same, --no-figures --no-mcap"

Timing = tuple[float, float, float]  # wall s, CPU s, the command's own loop_s (or NaN)


def run_command(argv: list[str], env: dict[str, str] | None = None) -> Timing:
    """(wall s, CPU s, loop_s) of one ``hri replay ... --json`` process (its CPU time
    with its children's: the figure children)."""
    c0, t0 = _child_cpu(), time.perf_counter()
    r = subprocess.run([*argv, "--json"], capture_output=True, text=True, cwd=ROOT,
                       timeout=900, env={**os.environ, **(env or {})})
    dt, dc = time.perf_counter() - t0, _child_cpu() - c0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(argv)}: exit {r.returncode}\n{r.stderr}")
    return dt, dc, float(json.loads(r.stdout)["loop_s"])


def in_process(fn: Callable[[], object]) -> Timing:
    """(wall s, CPU s, NaN) of ``fn()`` in this process."""
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0, float("nan")


def end_to_end(out: Path, repeat: int, smoke: bool, seconds: float
               ) -> tuple[dict[str, Timing], dict[str, Timing], float]:
    """The main job's rows (the loops with and without ground truth, each of
    :data:`COMMANDS`; ``smoke``: the first only) and the long log's (its loop, the
    command), each the fastest of ``repeat`` (by wall time), runs interleaved; and
    the long log's replayed seconds."""
    from hri_tools.replay.closed_loop import record_closed_loop
    from hri_tools.replay.run import ReplayOptions, ReplayRun, replay_log

    end = SMOKE_END if smoke else None
    extra = ["--end", str(SMOKE_END)] if smoke else []
    # the outputs' code is the main job's: in smoke, once is enough
    long_extra = ["--no-figures", "--no-mcap"] if smoke else []
    long_log = out / "exp3_long.mcap"
    record_closed_loop("exp3", long_log, duration=SMOKE_SECONDS if smoke else seconds, rgb=False,
                       labels=False)
    replay_log(LOG, options=ReplayOptions(end=0.2))  # load the compiled kernels
    replay_log(long_log, options=ReplayOptions(end=0.2))
    commands = COMMANDS[:1] if smoke else COMMANDS
    main: dict[str, list[Timing]] = {"truth": [], "no_truth": []}
    main |= {label: [] for label, _, _ in commands}
    long: dict[str, list[Timing]] = {LONG_LOOP: [], LONG_COMMAND: []}
    if not smoke:
        long[LONG_SERIAL] = []
        long[LONG_BARE] = []
    replayed = 0.0
    for _ in range(repeat):
        for truth, key in ((True, "truth"), (False, "no_truth")):
            main[key].append(in_process(lambda truth=truth: [
                replay_log(LOG, options=ReplayOptions(avoidance=av, end=end,
                                                      ground_truth=truth))
                for av in (True, False)]))
        for label, args, env in commands:
            main[label].append(run_command([HRI, "replay", str(LOG), "--compare", "-o",
                                            str(out / "e2e"), "--force", *args, *extra],
                                           env))
        kept: list[ReplayRun] = []  # the run, for its replayed seconds
        long[LONG_LOOP].append(in_process(lambda kept=kept: kept.append(replay_log(long_log))))
        replayed = len(kept[0].q) * kept[0].dt
        long[LONG_COMMAND].append(run_command([HRI, "replay", str(long_log), "-o",
                                               str(out / "long"), "--force", *long_extra]))
        if not smoke:
            long[LONG_SERIAL].append(run_command([HRI, "replay", str(long_log), "-o",
                                                  str(out / "long"), "--force"],
                                                 {"HRI_FORK": "0"}))
            long[LONG_BARE].append(run_command([HRI, "replay", str(long_log), "-o",
                                                str(out / "long"), "--force",
                                                "--no-figures", "--no-mcap"]))
    return ({k: min(v) for k, v in main.items()}, {k: min(v) for k, v in long.items()},
            replayed)


def _table(title: str, peer_label: str, rows: dict[str, Timing], peer: str) -> None:
    """Print ``rows`` as a markdown table against the row ``peer``."""
    pw, pc, _ = rows[peer]
    print(f"\n| {title} | wall s | × {peer_label} | CPU s | × {peer_label} (CPU) | "
          "loop_s, as the command reports it |\n| --- | ---: | ---: | ---: | ---: | ---: |")
    for label, (w, c, loop) in rows.items():
        own = f"{loop:.2f}" if loop == loop else ""
        print(f"| {label} | {w:.2f} | {w / pw:.2f} | {c:.2f} | {c / pc:.2f} | {own} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--repeat", type=int, default=5, help="runs per case (fastest kept)")
    ap.add_argument("--end-to-end-only", action="store_true",
                    help="only the end-to-end tables (no start-up, no first runs)")
    ap.add_argument("--seconds", type=float, default=60.0,
                    help=f"the long log's duration (s; --smoke: {SMOKE_SECONDS})")
    args = ap.parse_args()
    repeat = 1 if args.smoke else max(1, args.repeat)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; fastest of {repeat} run(s); load average "
          f"{os.getloadavg()[0]:.1f} at the start")
    if not args.end_to_end_only:
        rows = startup(repeat, args.smoke)
        peer, peer_cpu = dict(rows)['python -c "import click" (peer)']
        print("\n| command line | wall s | × import click | CPU s | × import click (CPU) |\n"
              "| --- | ---: | ---: | ---: | ---: |")
        for label, (s, c) in rows:
            print(f"| {label} | {s:.3f} | {s / peer:.1f} | {c:.3f} | {c / peer_cpu:.1f} |")
    with tempfile.TemporaryDirectory() as tmp:
        first = [] if args.end_to_end_only else first_runs(Path(tmp), args.smoke)
        if first:
            print("\n| first run after set-up | wall s | kernels compiled |\n"
                  "| --- | ---: | ---: |")
        for label, s, n in first:
            print(f"| {label} | {s:.2f} | {n} |")
        main_rows, long_rows, replayed = end_to_end(Path(tmp), repeat, args.smoke,
                                                    args.seconds)
    peer = "two replay loops, in-process (peer)"
    rows = {peer: main_rows.pop("truth"),
            "two replay loops, no ground truth": main_rows.pop("no_truth"), **main_rows}
    _table("main job, end to end", "its loops", rows, peer)
    _table(f"a {replayed:g} s log (exp3, closed loop), end to end", "its loop", long_rows,
           LONG_LOOP)
    lw, lc, _ = rows[peer]
    nw, nc, _ = rows["two replay loops, no ground truth"]
    cw, cc, _ = rows[COMMANDS[0][0]]
    gw, gc, _ = long_rows[LONG_LOOP]
    ow, oc, _ = long_rows[LONG_COMMAND]
    print(f"\nground truth costs the loop {lw / nw:.2f}× wall, {lc / nc:.2f}× CPU (goal ≤ 1.2); "
          f"the main job is {cw / lw:.2f}× its loops wall, {cc / lc:.2f}× CPU (goal ≤ 1.5); "
          f"the {replayed:g} s log {ow / gw:.2f}× its loop wall, {oc / gc:.2f}× CPU (goal ≤ "
          f"1.3); load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
