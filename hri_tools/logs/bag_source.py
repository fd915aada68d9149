"""Open a ROS 1 or ROS 2 bag with ``rosbags``, one connection at a time.

``rosbags.highlevel.AnyReader`` parses every connection's message definition
when it opens and fails as a whole on the first one it cannot parse (rosbag2
writes ``.srv`` text for service-event topics, for example). Here each
connection's definition is parsed on its own: the ones that do not parse (or
clash with a type already registered) are listed in :attr:`BagSource.unreadable`
and left out, the other connections of the same topic still read; a definition
that parses but whose ROS 2 hash (RIHS01) differs from the bag's is used, with a
line in :attr:`BagSource.warnings`.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from hri_tools.logs.errors import ConvertError


class BagMessage(NamedTuple):
    """One raw message: its connection, log (receive) time in ns and serialised bytes."""

    connection: Any
    log_time_ns: int
    raw: bytes


def one_line(exc: BaseException, limit: int = 160) -> str:
    """``exc`` as one line: its type and message, whitespace folded, at most ``limit`` chars."""
    text = " ".join(str(exc).split())
    text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return text if len(text) <= limit else text[:limit - 3] + "..."


@dataclass
class BagSource:
    """An open bag: readable connections, a typestore that decodes them, the left-out ones."""

    path: Path
    is_ros2: bool
    reader: Any
    connections: list[Any]
    typestore: Any
    #: topic -> why its connection(s) cannot be read (definition does not parse, ...).
    unreadable: dict[str, str] = field(default_factory=dict)
    #: topics of which no connection can be read (a subset of ``unreadable``)
    unreadable_topics: set[str] = field(default_factory=set)
    #: how many connections are left out
    unreadable_connections: int = 0
    #: one line each: definitions used although their hash differs
    warnings: list[str] = field(default_factory=list)

    def messages(self, connections: list[Any]) -> Iterator[BagMessage]:
        """Messages of ``connections`` in log-time order; a read failure raises
        :class:`ConvertError` (one line, e.g. a corrupt chunk)."""
        if not connections:
            return
        it = iter(self.reader.messages(connections=connections))
        count = 0
        while True:
            try:
                conn, t, raw = next(it)
            except StopIteration:
                return
            except Exception as exc:  # zstd/lz4/sqlite/struct errors of a damaged bag
                raise ConvertError(f"{self.path}: cannot read the bag after {count} "
                                   f"messages ({one_line(exc)})") from None
            count += 1
            yield BagMessage(conn, int(t), raw)

    def deserialize(self, raw: bytes, msgtype: str) -> Any:
        """Decode ``raw`` (CDR for ROS 2, ROS 1 serialisation otherwise)."""
        if self.is_ros2:
            return self.typestore.deserialize_cdr(raw, msgtype)
        return self.typestore.deserialize_ros1(raw, msgtype)

    def close(self) -> None:
        """Close the underlying reader."""
        self.reader.close()


def _types_of(conn: Any) -> dict[str, Any]:
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    fmt, data = conn.msgdef.format, conn.msgdef.data
    if fmt == MessageDefinitionFormat.MSG:
        return dict(get_types_from_msg(data, conn.msgtype))
    typs: dict[str, Any] = {}
    sep = "=" * 80 + "\n"
    if data.startswith(f"{sep}IDL: "):
        for part in data.split(sep)[1:]:
            _, idl = part.split("\n", 1)
            typs.update(get_types_from_idl(idl))
    else:
        typs.update(get_types_from_idl(data))
    return typs


def _add(unreadable: dict[str, str], topic: str, reason: str) -> None:
    unreadable[topic] = f"{unreadable[topic]}; {reason}" if topic in unreadable else reason


def _register(conns: list[Any], is_ros2: bool, unreadable: dict[str, str],
              warnings: list[str]) -> tuple[list, Any]:
    """A typestore of every connection whose definition parses; the others in ``unreadable``,
    a hash mismatch in ``warnings``."""
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.EMPTY)
    if conns and all(c.msgdef.format == MessageDefinitionFormat.NONE for c in conns):
        store.register(get_typestore(Stores.ROS2_HUMBLE).fielddefs)  # bags before rosbag2 v8
        return list(conns), store
    ok = []
    for c in conns:
        if c.msgdef.format == MessageDefinitionFormat.NONE:
            _add(unreadable, c.topic, f"type {c.msgtype}: the bag holds no message definition")
            continue
        try:
            store.register(_types_of(c))
            store.get_msgdef(c.msgtype)
        except Exception as exc:  # rosbags raises assorted parse and registration errors
            _add(unreadable, c.topic, f"type {c.msgtype}: message definition does not parse "
                                      f"({one_line(exc, 100)})")
            continue
        if is_ros2 and c.digest and c.digest.startswith("RIHS01_"):
            try:
                got = store.hash_rihs01(c.msgtype)
            except Exception as exc:  # rosbags: any failure here is reported, not fatal
                got = f"(not computable: {one_line(exc, 60)})"
            if got != c.digest:
                warnings.append(f"topic {c.topic}: type {c.msgtype}: the definition's hash "
                                f"{got} differs from the bag's {c.digest}; decoded with the "
                                "definition the bag holds")
        ok.append(c)
    return ok, store


def is_ros2_bag(src: Path) -> bool:
    """A ROS 2 bag (a rosbag2 directory, or a ``.db3`` / ``.mcap`` storage file), else ROS 1:
    decided by what ``src`` is (a directory; a file not starting with ``#ROSBAG``), never
    by its name."""
    if src.is_dir():
        return True
    try:
        with src.open("rb") as f:
            return not f.read(8).startswith(b"#ROSBAG")
    except OSError as exc:
        raise ConvertError(f"{src}: cannot read the bag ({one_line(exc)})") from None


def open_bag(src: Path) -> BagSource:
    """Open a ROS 1 ``.bag``, a rosbag2 directory or a ``.db3`` / ``.mcap`` storage file."""
    from rosbags.rosbag1 import Reader as Reader1
    from rosbags.rosbag2 import Reader as Reader2

    is_ros2 = is_ros2_bag(src)
    try:
        reader = Reader2(src) if is_ros2 else Reader1(src)
        reader.open()
    except Exception as exc:  # rosbags raises assorted errors on a non-bag
        raise ConvertError(f"{src}: cannot read the bag ({one_line(exc)})") from None
    unreadable: dict[str, str] = {}
    warnings: list[str] = []
    try:
        conns, store = _register(list(reader.connections), is_ros2, unreadable, warnings)
    except BaseException:
        reader.close()
        raise
    readable = {c.topic for c in conns}
    return BagSource(src, is_ros2, reader, conns, store, unreadable,
                     {t for t in unreadable if t not in readable},
                     len(reader.connections) - len(conns), warnings)
