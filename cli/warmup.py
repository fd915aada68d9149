"""``python -m cli.warmup``: warm numba's kernel cache (:mod:`hri_tools.warmup`),
saying on stderr which step runs (scripts/setup.sh calls it after an install).

``--jobs N`` (default: the machine's cores, at most 2) runs the step groups
(:data:`hri_tools.warmup.GROUPS`) side by side, each in a child ``python -m cli.warmup
--jobs 1 --step ...`` whose lines go to stderr as they come: compiling is one core's
work per process, so two cores take about half the time."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    """``python -m cli.warmup [--fixtures DIR] [--step NAME ...]``: each step with a
    counter on stderr; an error is one line, exit 2 (bad input) or 1 (failed check)."""
    from hri_tools import warmup
    from hri_tools.errors import HriError, InputError

    parser = argparse.ArgumentParser(prog="python -m cli.warmup",
                                     description=(warmup.__doc__ or "").split("\n\n")[0])
    parser.add_argument("--fixtures", type=Path, default=warmup.FIXTURES,
                        help="folder with the bundled fixtures (default: the checkout's)")
    parser.add_argument("--step", action="append", choices=list(warmup.STEPS), default=None,
                        help="run only this step (repeatable; default: all)")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                        help="warm-up processes side by side (default: the cores, at most 2)")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    if args.jobs < 1:
        print(f"hri warm-up: error: --jobs {args.jobs}: must be at least 1", file=sys.stderr)
        return 2
    groups = warmup.step_groups(tuple(args.step or warmup.STEPS), args.jobs)
    if len(groups) > 1:
        code = _side_by_side(groups, args.fixtures)
        if code == 0:
            print(f"hri warm-up: done in {time.perf_counter() - started:.0f} s "
                  f"({len(groups)} processes)", file=sys.stderr)
        return code
    last = [started]

    def say(i: int, n: int, name: str) -> None:
        now = time.perf_counter()
        took = f"  (previous step {now - last[0]:.0f} s)" if i > 1 else ""
        last[0] = now
        doc = " ".join((warmup.STEPS[name].__doc__ or name).split("\n\n")[0].split())
        print(f"hri warm-up: [{i}/{n}] {name}: {doc}{took}", file=sys.stderr, flush=True)

    try:
        warmup.warm_up(fixtures=args.fixtures, steps=groups[0], on_step=say)
    except InputError as exc:
        print(f"hri warm-up: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except HriError as exc:
        print(f"hri warm-up: failed: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    print(f"hri warm-up: done in {time.perf_counter() - started:.0f} s", file=sys.stderr)
    return 0


def _side_by_side(groups: list[tuple[str, ...]], fixtures: Path) -> int:
    """Each group in a child warm-up at once; the first failing child's exit status
    (each child prints its own error line), else 0. Ctrl-C ends them all."""
    procs = [subprocess.Popen([sys.executable, "-m", "cli.warmup", "--jobs", "1",
                               "--fixtures", str(fixtures),
                               *(a for step in g for a in ("--step", step))])
             for g in groups]
    try:
        codes = [p.wait() for p in procs]
    except BaseException:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait()
        raise
    return next((c for c in codes if c != 0), 0)


if __name__ == "__main__":
    raise SystemExit(main())
