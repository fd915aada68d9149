"""Shared CLI helpers: error mapping, JSON output, the rich console, the output guard
(:func:`writes_outputs`, ``--force``) and checked option types."""

from __future__ import annotations

import functools
import inspect
import json
import math
import os
import signal
import threading
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import click
from rich.console import Console

from hri_tools.errors import CheckFailedError, HriError, InputError

console = Console()
err_console = Console(stderr=True)


def version_string() -> str:
    """``hri X.Y.Z``."""
    from hri_tools import __version__  # importlib.metadata: only when asked

    return f"hri {__version__}"


def _to_jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def strict(obj: Any) -> Any:
    """``obj`` with every non-finite float (NaN, ±Infinity) replaced by None, so that
    the JSON is strict (RFC 8259: JavaScript's ``JSON.parse`` refuses ``NaN``)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    if type(obj).__module__ == "numpy":
        return strict(_to_jsonable(obj))
    return obj


def emit_json(data: Any) -> None:
    """Print ``data`` as strict JSON on stdout (numpy arrays become lists; NaN and
    infinities become ``null``)."""
    click.echo(json.dumps(strict(data), indent=2, default=_to_jsonable, sort_keys=False,
                          allow_nan=False))


def _print_error(prefix: str, message: str) -> None:
    err_console.print(f"hri: {prefix}{' '.join(str(message).split())}", markup=False,
                      highlight=False, soft_wrap=True)


_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _unsafe(frame: Any) -> bool:
    """Where an exception would be printed as "Exception ignored" and lost: a
    finaliser (``__del__``), or llvmlite's ctypes callbacks (numba compiling)."""
    if frame is not None and "llvmlite" in frame.f_code.co_filename:
        return True
    while frame is not None:
        if frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _on_signal(signum: int, frame: Any) -> None:
    """SIGINT and SIGTERM stop a command as Ctrl-C does (KeyboardInterrupt): outputs
    finished and kept as .partial. Never where the exception would be lost
    (:func:`_unsafe`): there the signal is re-sent a moment later."""
    if _unsafe(frame):
        timer = threading.Timer(0.01, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()
        return
    raise KeyboardInterrupt(f"signal {signum}")


def _install_signals() -> dict[int, Any]:
    """Install :func:`_on_signal`; returns the previous handlers (none off the main
    thread)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, _on_signal) for sig in _SIGNALS}


def run(group: Callable[..., Any], args: Sequence[str] | None = None) -> int:
    """Invoke a click group on ``args`` (default: ``sys.argv[1:]``); map library errors
    to one line and an exit code.

    Called for the console script (``args`` None), a signal after the command's end
    is ignored (only exiting remains: no traceback from a finaliser, no partial
    message for a complete output); called in-process, the handlers are restored.
    """
    old = _install_signals()
    try:
        return _run(group, args)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, signal.SIG_IGN if args is None else handler)


def _run(group: Callable[..., Any], args: Sequence[str] | None) -> int:
    from hri_tools.atomic import OutputInterrupted, wrapped_interrupt

    try:
        group.main(args=None if args is None else list(args),  # type: ignore[attr-defined]
                   standalone_mode=False)
    except (Interrupted, OutputInterrupted) as exc:
        _print_error("", str(exc))
        return 130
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
        _print_error("error: ", str(exc))
        return 2
    except CheckFailedError as exc:
        _print_error("check failed: ", str(exc))
        return 1
    except HriError as exc:
        _print_error("error: ", str(exc))
        return 1
    except KeyboardInterrupt:
        err_console.print("hri: interrupted")
        return 130
    except (SystemError, ImportError) as exc:  # a signal inside a C extension's callback
        if wrapped_interrupt(exc) is None:
            raise
        err_console.print("hri: interrupted")
        return 130
    except OSError as exc:  # the file system refused: a path, a permission, a full disk
        where = f"{exc.filename}: " if exc.filename else ""
        _print_error("error: ", f"{where}{exc.strerror or exc}")
        return 2
    except MemoryError:
        _print_error("error: ", "out of memory (an input asks for more than this machine "
                                "has; its size should have been capped: please report it)")
        return 1
    return 0


# -- the output guard ----------------------------------------------------------------

class Interrupted(Exception):  # noqa: N818 - not an error: exit 130
    """SIGINT/SIGTERM stopped a command; the message says which partial outputs remain."""


def _paths(values: Iterable[Any]) -> list[str]:
    out: list[str] = []
    for v in values:
        if v is None:
            continue
        if isinstance(v, (tuple, list)):
            out.extend(str(x) for x in v if x is not None)
        else:
            out.append(str(v))
    return out


def writes_outputs(*, inputs: Sequence[str] = (), files: Sequence[str] = (),
                   folders: Sequence[str] = ()) -> Callable[[Callable[..., Any]],
                                                            Callable[..., Any]]:
    """Give a command ``--force`` and the output guard (``hri_tools.atomic``).

    ``inputs``, ``files`` and ``folders`` name the command's parameters holding
    input paths, output files and output folders. Before the command runs, every
    output is checked (not an input, not existing unless --force, creatable);
    while it runs, every atomic write is checked the same way; on Ctrl-C or
    SIGTERM an output file written so far is kept as ``<name>.partial``. A
    command taking a ``force`` parameter receives the flag (to stage folders
    whose names it computes itself).
    """
    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        wants_force = "force" in inspect.signature(fn).parameters

        @functools.wraps(fn)
        def wrapper(*args: Any, force: bool = False, **kwargs: Any) -> Any:
            from hri_tools import atomic

            ins = _paths(kwargs.get(n) for n in inputs)
            outs = _paths(kwargs.get(n) for n in files)
            for out in outs:
                atomic.check_output(out, inputs=ins, force=force)
            for d in _paths(kwargs.get(n) for n in folders):
                atomic.check_output(d, inputs=ins, force=force, folder=True)
            if wants_force:
                kwargs["force"] = force
            try:
                with atomic.output_policy(force=force, inputs=ins), \
                        atomic.interrupted_output(outs):
                    return fn(*args, **kwargs)
            except KeyboardInterrupt as exc:  # before click turns it into a bare Abort
                msg = str(exc) if isinstance(exc, atomic.OutputInterrupted) else \
                    atomic.interrupted_message([])
                raise Interrupted(msg) from None

        return click.option("--force", is_flag=True,
                            help="Overwrite existing outputs (never an input).")(wrapper)
    return decorate


# -- checked option types ------------------------------------------------------------

class CheckedFloat(click.ParamType):
    """A finite float (no nan, no inf), optionally bounded: ``min``/``max`` inclusive
    unless ``open_min``/``open_max``."""

    name = "float"

    def __init__(self, min: float | None = None, max: float | None = None, *,
                 open_min: bool = False, open_max: bool = False) -> None:
        self.min, self.max = min, max
        self.open_min, self.open_max = open_min, open_max

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> float:
        try:
            x = float(value)
        except (TypeError, ValueError):
            self.fail(f"{_short(value)} is not a number", param, ctx)
        if not math.isfinite(x):
            self.fail(f"{_short(value)} is not finite", param, ctx)
        lo, hi = self.min, self.max
        if lo is not None and (x <= lo if self.open_min else x < lo):
            self.fail(f"{x:g} must be {'>' if self.open_min else '>='} {lo:g}", param, ctx)
        if hi is not None and (x >= hi if self.open_max else x > hi):
            self.fail(f"{x:g} must be {'<' if self.open_max else '<='} {hi:g}", param, ctx)
        return x


#: Any finite float.
FINITE = CheckedFloat()
#: A finite float >= 0 (times from the start, tolerances).
NON_NEGATIVE = CheckedFloat(0.0)
#: A finite float > 0 (durations).
POSITIVE = CheckedFloat(0.0, open_min=True)
#: A seed: an integer 0 .. 2**32 - 1 (numpy's range).
SEED = click.IntRange(0, 2**32 - 1)


def _short(value: Any) -> str:
    import reprlib

    return reprlib.repr(value)


def parse_floats(text: str, what: str) -> Any:
    """Parse ``"1,2,3"`` into a float array; a bad value raises :class:`InputError`."""
    import numpy as np

    parts = [p.strip() for p in text.split(",") if p.strip() != ""]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{what}: not a comma-separated list of numbers: "
                         f"{_short(text)}") from None
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what}: values must be finite: {_short(text)}")
    return arr
