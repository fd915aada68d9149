"""``python -m cli.warmup``: warm numba's kernel cache (:mod:`hri_tools.warmup`),
saying on stderr which step runs (scripts/setup.sh calls it after an install)."""

from __future__ import annotations

import argparse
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
    args = parser.parse_args(argv)
    started = time.perf_counter()
    last = [started]

    def say(i: int, n: int, name: str) -> None:
        now = time.perf_counter()
        took = f"  (previous step {now - last[0]:.0f} s)" if i > 1 else ""
        last[0] = now
        doc = " ".join((warmup.STEPS[name].__doc__ or name).split("\n\n")[0].split())
        print(f"hri warm-up: [{i}/{n}] {name}: {doc}{took}", file=sys.stderr, flush=True)

    try:
        warmup.warm_up(fixtures=args.fixtures, steps=tuple(args.step or warmup.STEPS),
                       on_step=say)
    except InputError as exc:
        print(f"hri warm-up: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except HriError as exc:
        print(f"hri warm-up: failed: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    print(f"hri warm-up: done in {time.perf_counter() - started:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
