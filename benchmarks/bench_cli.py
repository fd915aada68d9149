"""The command line: start-up per command, the first run after set-up, and the README's
main job end to end against its replay loops.

Usage: .venv/bin/python benchmarks/bench_cli.py [--smoke] [--repeat N] [--end-to-end-only]

Start-up: each command line runs ``--repeat`` times (default 5) as a fresh process
(the console script ``.venv/bin/hri``); the fastest wall time is reported (as
``timeit`` does: on a shared machine the slower runs measure the other jobs) with
its ratio to the peer, ``python -c "import click"`` measured the same way.

First run: on an empty kernel cache (``NUMBA_CACHE_DIR`` in a temporary folder), the
replay step of the warm-up (``python -m cli.warmup --step replay``, what
scripts/setup.sh runs), then the main job (``hri replay fixtures/exp1_closed_loop.mcap
--compare -o DIR``) twice, each a fresh process, with the kernels each compiled
(numba's compile event, :func:`cli.compiling.compiles_recorded`).

End to end: the main job's wall time (a fresh process, outputs included) against
its two replay loops (``replay_log`` with and without avoidance) run in-process
after a first run that loads the kernels, and the loop with and without the
ground-truth distances; the command again without the figures and without any
output file but ``metrics.json`` (what the outputs cost), and
the job in-process (``run_job``) with its figures drawn in the caller or by the
figure workers. The CPU time of a command
(user + system) counts its figure workers (children it waits for). Runs are
interleaved (loops, then each command line, ``--repeat`` times) so that a load
change on the shared machine moves every row alike. ``--end-to-end-only``: this
table alone. ``--smoke``: one run each, the first 1.5 s of the log, no per-command
``--help`` rows, no first runs.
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

    if not smoke:
        cases += [(f"hri {name} --help", [HRI, name, "--help"], None) for name in COMMANDS]
    return [(label, fastest(argv, repeat, env)) for label, argv, env in cases]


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


#: The main job's command lines: label, extra arguments.
COMMANDS = (("hri replay ... --compare -o DIR (whole command)", ()),
            ("the same, --no-figures", ("--no-figures",)),
            ("the same, --no-figures --no-mcap", ("--no-figures", "--no-mcap")))

#: The in-process job (``run_job``, outputs included), figures drawn in the caller
#: one at a time (as before issue 16's workers) or by the figure workers.
JOBS = {False: "run_job in-process, figures drawn in the caller",
        True: "run_job in-process, figure workers (the command, a core free)"}


def end_to_end(out: Path, repeat: int, smoke: bool
               ) -> tuple[dict[str, tuple[float, float]], dict[str, tuple[float, float]]]:
    """(the loops: (wall s, CPU s) with and without ground truth, the fastest of
    ``repeat``; each of :data:`COMMANDS`: the same), runs interleaved."""
    from hri_tools.config import load as load_config
    from hri_tools.replay.report import ReplayJob, run_job
    from hri_tools.replay.run import ReplayOptions, replay_log

    end = 1.5 if smoke else None
    replay_log(LOG, options=ReplayOptions(end=0.2))  # load the compiled kernels
    loops: dict[str, list[tuple[float, float]]] = {"truth": [], "no_truth": []}
    cmds: dict[str, list[tuple[float, float]]] = {label: [] for label, _ in COMMANDS}
    cmds |= {label: [] for label in JOBS.values()}
    config = load_config(None)
    extra = ["--end", "1.5"] if smoke else []
    for _ in range(repeat):
        for truth, key in ((True, "truth"), (False, "no_truth")):
            t0, c0 = time.perf_counter(), time.process_time()
            for avoidance in (True, False):
                replay_log(LOG, options=ReplayOptions(avoidance=avoidance, end=end,
                                                      ground_truth=truth))
            loops[key].append((time.perf_counter() - t0, time.process_time() - c0))
        for workers in (False, True):
            c0, t0 = _child_cpu() + time.process_time(), time.perf_counter()
            run_job(ReplayJob(str(LOG), str(out / "job"), config, ReplayOptions(end=end),
                              "avoidance"), workers=workers)
            cmds[JOBS[workers]].append((time.perf_counter() - t0,
                                        _child_cpu() + time.process_time() - c0))
        for label, args in COMMANDS:
            cmds[label].append(run_timed([HRI, "replay", str(LOG), "--compare", "-o",
                                          str(out / "e2e"), "--force", *args, *extra]))
    return ({k: min(v) for k, v in loops.items()}, {k: min(v) for k, v in cmds.items()})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--repeat", type=int, default=5, help="runs per case (fastest kept)")
    ap.add_argument("--end-to-end-only", action="store_true",
                    help="only the main job against its loops (no start-up, no first runs)")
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
        loops, cmds = end_to_end(Path(tmp), repeat, args.smoke)
    (lw, lc), (nw, nc) = loops["truth"], loops["no_truth"]
    print("\n| main job, end to end | wall s | × its loops | CPU s | × its loops (CPU) |\n"
          "| --- | ---: | ---: | ---: | ---: |")
    print(f"| two replay loops, in-process (peer) | {lw:.2f} | 1.00 | {lc:.2f} | 1.00 |")
    print(f"| two replay loops, no ground truth | {nw:.2f} | {nw / lw:.2f} | {nc:.2f} | "
          f"{nc / lc:.2f} |")
    for label, (cw, cc) in cmds.items():
        print(f"| {label} | {cw:.2f} | {cw / lw:.2f} | {cc:.2f} | {cc / lc:.2f} |")
    cw, cc = cmds[COMMANDS[0][0]]
    print(f"\nground truth costs the loop {lw / nw:.2f}× wall, {lc / nc:.2f}× CPU (goal ≤ 1.2); "
          f"the whole command is {cw / lw:.2f}× its loops wall, {cc / lc:.2f}× CPU (goal ≤ 1.5); "
          f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
