"""The one YAML reader (configurations, extrinsics, scenarios, observations).

Safe by construction: the file is read up to :data:`MAX_BYTES`, decoded as
strict UTF-8 (:func:`read_text`; ``hri compare`` reads ``metrics.json`` with it
too), its events scanned (no recursion, constant memory) to refuse aliases
(``*name``: the "billion laughs" expansion) and nesting deeper than
:data:`MAX_DEPTH`, and only then composed with PyYAML's safe loader. Every
failure is one :class:`YamlError` line naming the file and, when known, the line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hri_tools.errors import InputError

#: Largest input text file read whole (bytes): a YAML file, a ``metrics.json``.
MAX_BYTES = 16 * 1024 * 1024
#: Deepest nesting of mappings and sequences.
MAX_DEPTH = 32


class YamlError(InputError):
    """A YAML file cannot be read safely: unreadable, not UTF-8, not YAML, aliases,
    too deep or too large. ``.path`` the file, ``.line`` the line (None: unknown),
    ``.reason`` the message without the path."""

    def __init__(self, message: str, *, path: str | Path, line: int | None = None) -> None:
        where = f" (line {line})" if line is not None else ""
        super().__init__(f"{path}: {message}{where}")
        self.path = str(path)
        self.line = line
        self.reason = f"{message}{where}"


def _line(mark: Any) -> int | None:
    return None if mark is None else int(mark.line) + 1


def read_text(path: str | Path, *, max_bytes: int = MAX_BYTES) -> str:
    """The file at ``path`` as text: at most ``max_bytes`` (bytes), strict UTF-8;
    else :class:`YamlError` (``.reason``: cannot read, larger than the cap, not UTF-8)."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise YamlError(f"cannot read: {exc.strerror or exc}", path=p) from None
    if len(data) > max_bytes:
        raise YamlError(f"larger than the {max_bytes} byte cap", path=p)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise YamlError(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                        f"{exc.start})", path=p, line=line) from None


def loads(text: str, *, source: str | Path, max_depth: int = MAX_DEPTH) -> Any:
    """Parse YAML ``text`` (from ``source``, for messages) safely; see the module doc."""
    import yaml  # here, not at import: metrics.json's reader uses read_text only

    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.AliasEvent):
                raise YamlError(f"YAML alias *{event.anchor} is not allowed (aliases can "
                                "expand without bound)", path=source,
                                line=_line(event.start_mark))
            if isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > max_depth:
                    raise YamlError(f"nested deeper than the cap of {max_depth} levels",
                                    path=source, line=_line(event.start_mark))
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
        return yaml.load(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or "syntax error"
        line = _line(mark)
        where = f" (line {line})" if line is not None else ""
        err = YamlError(f"not valid YAML{where}: {' '.join(str(problem).split())[:120]}",
                        path=source)
        err.line = line
        raise err from None
    except (ValueError, OverflowError, RecursionError) as exc:  # e.g. a 5000-digit integer
        raise YamlError(f"value cannot be read: {str(exc)[:80]}", path=source) from None


def load(path: str | Path, *, max_bytes: int = MAX_BYTES, max_depth: int = MAX_DEPTH) -> Any:
    """Read and parse the YAML file at ``path`` safely (``None`` for an empty file)."""
    return loads(read_text(path, max_bytes=max_bytes), source=path, max_depth=max_depth)
