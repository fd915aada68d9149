"""hri: log replay and offline analysis of a human-robot-interaction safety system.

The subpackages re-export their public names lazily (PEP 562): ``from hri_tools.robot
import load_robot`` imports ``hri_tools.robot.model`` on first use, so that importing a
package costs nothing until one of its names is used (the CLI starts in a fraction of a
second; numba, scipy, matplotlib and open3d load only where a command needs them).

Importing the package makes numba's kernel cache safe to share between processes once
numba loads (:mod:`hri_tools.kernel_cache`: a one-shot import hook, numba not imported).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from hri_tools.kernel_cache import install_when_numba_loads

install_when_numba_loads()

#: The distribution name on PyPI (the console script stays ``hri``).
DISTRIBUTION = "hri-tools"

__all__ = ["DISTRIBUTION", "__version__", "lazy_exports"]


def _version() -> str:
    """The installed distribution's version (importlib.metadata costs ~0.1 s: on use)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0.0.0+unknown"


def __getattr__(name: str) -> Any:
    """``__version__``, looked up on first use."""
    if name == "__version__":
        value = globals()["__version__"] = _version()
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def lazy_exports(namespace: dict[str, Any], exports: dict[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A package's PEP 562 ``__getattr__`` and ``__dir__`` for names imported on first use.

    ``namespace`` is the package's ``globals()``; ``exports`` maps each public name to
    the module that defines it (relative to the package, or absolute when it starts
    with ``hri_tools.``), or to ``"."`` for a submodule re-exported under its own
    name. A resolved name is cached in the package's namespace, so it is looked up once.
    """
    package = namespace["__name__"]

    def getattr_(name: str) -> Any:
        try:
            where = exports[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        if where == ".":
            value = importlib.import_module(f"{package}.{name}")
        else:
            module = where if where.startswith("hri_tools.") else f"{package}.{where}"
            value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def dir_() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return getattr_, dir_
