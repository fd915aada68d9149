"""Shared CLI helpers: error mapping, JSON output, the rich console."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import click
import numpy as np
from rich.console import Console

from hri_tools import __version__
from hri_tools.errors import CheckFailedError, HriError, InputError

console = Console()
err_console = Console(stderr=True)


def version_string() -> str:
    """``hri X.Y.Z``."""
    return f"hri {__version__}"


def _to_jsonable(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def emit_json(data: Any) -> None:
    """Print ``data`` as JSON on stdout (numpy arrays become lists)."""
    click.echo(json.dumps(data, indent=2, default=_to_jsonable, sort_keys=False))


def run(group: Callable[..., Any]) -> int:
    """Invoke a click group; map library errors to one line and an exit code."""
    try:
        group.main(standalone_mode=False)  # type: ignore[attr-defined]
    except click.exceptions.Abort:
        err_console.print("hri: aborted")
        return 130
    except click.UsageError as exc:
        where = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
        err_console.print(f"hri: error: {exc.format_message()}{where}", markup=False,
                          highlight=False, soft_wrap=True)
        return 2
    except click.ClickException as exc:
        err_console.print(f"hri: error: {exc.format_message()}", markup=False,
                          highlight=False, soft_wrap=True)
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except InputError as exc:
        err_console.print(f"hri: error: {exc}", markup=False, highlight=False,
                          soft_wrap=True)
        return 2
    except CheckFailedError as exc:
        err_console.print(f"hri: check failed: {exc}", markup=False, highlight=False,
                          soft_wrap=True)
        return 1
    except HriError as exc:
        err_console.print(f"hri: error: {exc}", markup=False, highlight=False,
                          soft_wrap=True)
        return 1
    except KeyboardInterrupt:
        err_console.print("hri: interrupted")
        return 130
    return 0


def parse_floats(text: str, what: str) -> np.ndarray:
    """Parse ``"1,2,3"`` into a float array; a bad value raises :class:`InputError`."""
    parts = [p.strip() for p in text.split(",") if p.strip() != ""]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{what}: not a comma-separated list of numbers: {text!r}") from None
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what}: values must be finite: {text!r}")
    return arr
