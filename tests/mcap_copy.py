"""A filtered copy of an MCAP log through the official ``mcap`` library (the tests'
way to derive a log from a fixture without our writer)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path


def copy_log(src: Path, dst: Path, *, drop: Iterable[str] = (),
             first_s: float | None = None) -> Path:
    """``dst``: log ``src`` with all its metadata and its messages in log-time order,
    less the topics in ``drop`` and, with ``first_s``, those from ``first_s`` seconds
    (log time) after its first message on; schemas and channels as the messages need."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    dropped = set(drop)
    with open(src, "rb") as f_in, open(dst, "wb") as f_out:
        reader = make_reader(f_in)
        end = None
        if first_s is not None:
            end = reader.get_summary().statistics.message_start_time + int(first_s * 1e9)
        w = Writer(f_out)
        w.start(profile="ros2", library="test")
        for md in reader.iter_metadata():
            w.add_metadata(md.name, md.metadata)
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, msg in reader.iter_messages(ending_before=end,
                                                         log_time_order=True):
            if channel.topic in dropped:
                continue
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding,
                                                       schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(channel.topic,
                                                          channel.message_encoding,
                                                          schemas[schema.id])
            w.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time)
        w.finish()
    return dst
