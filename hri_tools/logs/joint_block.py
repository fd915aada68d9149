"""Every JointState of a topic decoded at once, when the messages share one layout.

A robot driver publishes the same names, in the same order, with the same frame
id, at every sample: then every message has the same length and the same bytes
everywhere except the stamp and the numbers. :func:`decode_block` checks exactly
that (byte for byte, against the first message) and reads stamps, positions and
velocities as strided views of all the messages stacked; it returns None when
the messages differ in any other byte, and the caller decodes them one by one
(:func:`cdr_decode.joint_state`), which gives the same values. Blocks are checked
by :func:`validate.joint_arrays`, as single messages are.

:func:`read_trajectory` takes the messages from the compiled chunk scan on an
indexed log (:mod:`chunk_scan`), else from :meth:`LogReader.messages`.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from itertools import islice
from typing import TYPE_CHECKING

import numpy as np

from hri_tools.logs.cdr_decode import CdrError, Cursor, joint_state
from hri_tools.logs.errors import LogValueError
from hri_tools.logs.interpolate import JointTrajectory
from hri_tools.logs.validate import BadValueError, joint_arrays

if TYPE_CHECKING:
    from hri_tools.logs.reader import LogReader

_HEADER = 4  # CDR encapsulation header


@dataclass(frozen=True)
class JointBlock:
    """Stamps (N,) ns, names, positions (N, n) and velocities (N, n) or None."""

    stamps_ns: np.ndarray
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray | None


def _layout(first: bytes) -> tuple[tuple[str, ...], list[tuple[int, int]]]:
    """Names and the (offset, count) of the position, velocity and effort doubles."""
    msg = joint_state(first)  # raises CdrError on a bad first message
    c = Cursor(first)
    c.header()
    c.align(4)
    for _ in range(c.u32()):
        c.string()
    seqs = []
    for _ in range(3):
        n = c.u32()
        if n:
            c.align(8)
        seqs.append((_HEADER + c.pos, n))
        c.pos += 8 * n
    return msg.names, seqs


def decode_block(datas: Sequence[bytes]) -> JointBlock | None:
    """All messages at once (module doc), or None when their layouts differ."""
    if not datas:
        return None
    size = len(datas[0])
    if any(len(d) != size for d in datas):
        return None
    return decode_rows(np.frombuffer(b"".join(datas), dtype=np.uint8).reshape(len(datas), size))


def decode_rows(raw: np.ndarray) -> JointBlock | None:
    """:func:`decode_block` of messages given as the rows of one (N, L) uint8 array."""
    if raw.shape[0] == 0:
        return None
    size = raw.shape[1]
    names, seqs = _layout(raw[0].tobytes())
    n = len(names)
    if len(set(names)) != n or seqs[0][1] != n:
        return None
    varying = sorted([(_HEADER, _HEADER + 8)] + [(o, o + 8 * k) for o, k in seqs if k])
    start = 0
    for a, b in [*varying, (size, size)]:  # the fixed byte ranges between them
        if a > start and not bool((raw[:, start:a] == raw[0, start:a]).all()):
            return None
        start = max(start, b)
    sec = raw[:, _HEADER:_HEADER + 4].copy().view("<i4").ravel().astype(np.int64)
    nsec = raw[:, _HEADER + 4:_HEADER + 8].copy().view("<u4").ravel().astype(np.int64)

    def doubles(off: int, count: int) -> np.ndarray:
        return raw[:, off:off + 8 * count].copy().view("<f8").astype(float).reshape(-1, count)

    pos = doubles(*seqs[0])
    vel = doubles(*seqs[1]) if seqs[1][1] == n else None
    if seqs[1][1] not in (0, n) or seqs[2][1] not in (0, n):
        return None  # the message-by-message pass names the bad field
    eff = doubles(*seqs[2]) if seqs[2][1] == n else None  # checked as one message's
    joint_arrays(names, pos, vel, eff)  # raises validate.BadValueError
    return JointBlock(sec * 1_000_000_000 + nsec, names, pos, vel)


def block_trajectory(datas: Iterator[bytes], topic: str,
                     batch: int = 65536) -> JointTrajectory | None:
    """A topic's messages decoded a batch at a time by :func:`decode_block`; None (then
    decode them one by one) unless every batch has the first one's layout, none is
    malformed and the stamps never go backwards."""
    blocks: list[JointBlock] = []
    while True:
        chunk = list(islice(datas, batch))
        if not chunk:
            break
        try:
            b = decode_block(chunk)
        except CdrError:
            return None  # the message-by-message pass names the bad message
        if b is None or (blocks and (b.names != blocks[0].names or
                                     (b.velocity is None) != (blocks[0].velocity is None))):
            return None
        blocks.append(b)
        if len(chunk) < batch:
            break
    if not blocks:
        return None
    return _join(topic, blocks)


def read_trajectory(reader: LogReader, topic: str, start_ns: int | None,
                    end_ns: int | None) -> JointTrajectory | None:
    """Every joint state of ``topic`` logged in [start_ns, end_ns), decoded as blocks;
    None when they do not share one layout (then decode them one by one)."""
    from hri_tools.logs.chunk_scan import chunk_groups

    try:
        chunks = chunk_groups(reader, [topic], start_ns, end_ns)
        if chunks is None:
            return block_trajectory((bytes(m.data) for _, m in
                                     reader.messages([topic], start_ns, end_ns)), topic)
        blocks = []
        for buf, groups in chunks:
            g = groups[topic]
            if len(g.log_time) == 0:
                continue
            rows = g.rows(buf)
            b = decode_rows(rows) if rows is not None else None
            if b is None or (blocks and (b.names != blocks[0].names or
                                         (b.velocity is None) != (blocks[0].velocity is None))):
                return None
            blocks.append(b)
    except CdrError:
        return None
    except BadValueError as exc:
        raise LogValueError(reader.path, topic, exc.field, exc.detail) from None
    if not blocks:
        return None
    return _join(topic, blocks)


def _join(topic: str, blocks: list[JointBlock]) -> JointTrajectory | None:
    stamps = np.concatenate([b.stamps_ns for b in blocks])
    if not bool(np.all(np.diff(stamps) >= 0)):
        return None
    vel = None if blocks[0].velocity is None else \
        np.concatenate([b.velocity for b in blocks if b.velocity is not None])
    return JointTrajectory(topic, blocks[0].names, stamps,
                           np.concatenate([b.position for b in blocks]), vel)
