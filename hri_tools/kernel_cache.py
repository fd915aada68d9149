"""A numba kernel cache that several processes can share.

numba writes each cache file atomically (a temp file, then ``os.replace``), but adding
a signature to a kernel is a read-modify-write of that kernel's index (``*.nbi``): two
processes compiling two signatures of one kernel at once both pick data file ``N``
(``*.N.nbc``), and the index can end up naming the other signature's machine code — a
crash (``NRT_adapt_ndarray_to_python ... descr is NULL``) or wrong numbers at the next
load. A load can likewise read an index, then a data file rewritten in between by a
process that saw another version of the source.

:func:`install` makes every save hold an exclusive ``flock`` on the cache folder and
every load a shared one, so the processes of ``--jobs N``, the test workers and the
commands they start never interleave a save with another save or a load.
:func:`install_when_numba_loads` does it without importing numba: a one-shot import
hook runs :func:`install` right after numba's import (the package ``hri_tools`` calls
it, so any process that imports the library is covered, and commands that never use
numba pay nothing).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import importlib.machinery
    from types import ModuleType

__all__ = ["AfterImport", "install", "install_when_numba_loads", "installed"]


class AfterImport:
    """Run ``callback`` once, right after the top-level module ``name`` is imported
    (then the finder removes itself from ``sys.meta_path``). A meta path finder (it
    needs only ``find_spec``; not derived from ``importlib.abc``, whose import costs
    more than the rest of the package)."""

    def __init__(self, name: str, callback: Callable[[], None]) -> None:
        self.name = name
        self.callback = callback

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname != self.name:
            return None
        import importlib.util

        with contextlib.suppress(ValueError):
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        run_module = loader.exec_module
        callback = self.callback

        def exec_module(module: ModuleType) -> None:
            run_module(module)
            callback()

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


@contextlib.contextmanager
def _folder_locked(path: str, mode: int) -> Iterator[None]:
    """Hold ``flock(mode)`` on the cache folder ``path``; nothing to lock (and nothing
    to read) while the folder does not exist."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    except FileNotFoundError:
        yield
        return
    try:
        fcntl.flock(fd, mode)
        yield
    finally:
        os.close(fd)  # releases the lock


def installed() -> bool:
    """Whether numba is imported and its cache files are locked."""
    caching = sys.modules.get("numba.core.caching")
    return caching is not None and getattr(caching.IndexDataCacheFile.save, "_hri_locked",
                                           False)


def install() -> None:
    """Lock numba's cache files (imports numba; idempotent): a save exclusively, a load
    shared, on the kernel's cache folder."""
    from numba.core import caching

    cls: Any = caching.IndexDataCacheFile
    if getattr(cls.save, "_hri_locked", False):
        return
    save, load = cls.save, cls.load

    def locked_save(self: Any, key: Any, data: Any) -> None:
        with _folder_locked(self._cache_path, fcntl.LOCK_EX):
            return save(self, key, data)

    def locked_load(self: Any, key: Any) -> Any:
        with _folder_locked(self._cache_path, fcntl.LOCK_SH):
            return load(self, key)

    locked_save._hri_locked = True  # type: ignore[attr-defined]
    cls.save, cls.load = locked_save, locked_load


def install_when_numba_loads() -> None:
    """:func:`install` now if numba is imported, else right after its import."""
    if "numba" in sys.modules:
        install()
    elif not any(isinstance(f, AfterImport) and f.callback is install for f in sys.meta_path):
        sys.meta_path.insert(0, AfterImport("numba", install))
