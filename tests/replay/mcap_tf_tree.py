"""Reading a log's robot description and TF tree with the official ``mcap`` reader and
``mcap_ros2``'s decoder (not ours), for the Foxglove-readiness tests."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


@dataclass
class McapLog:
    """Every decoded message by topic ((log time, message) pairs), the channels'
    schema names and metadata."""

    messages: dict[str, list[tuple[int, Any]]] = field(default_factory=lambda: defaultdict(list))
    schema: dict[str, str] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)


def read_mcap(path: Path, topics: list[str] | None = None) -> McapLog:
    """Decode ``topics`` (default all) of the MCAP file at ``path``."""
    out = McapLog()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        for ch in summary.channels.values():
            out.schema[ch.topic] = summary.schemas[ch.schema_id].name
            out.metadata[ch.topic] = dict(ch.metadata)
        for _, ch, msg, dec in reader.iter_decoded_messages(topics=topics,
                                                             log_time_order=True):
            out.messages[ch.topic].append((msg.log_time, dec))
    return out


def transform(ts: Any) -> np.ndarray:
    """4×4 of a decoded ``geometry_msgs/TransformStamped``."""
    t, r = ts.transform.translation, ts.transform.rotation
    x, y, z, w = r.x, r.y, r.z, r.w
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = [t.x, t.y, t.z]
    return T


def stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def parents(log: McapLog) -> dict[str, set[str]]:
    """child frame → every parent it has across ``/tf_static`` and ``/tf``."""
    out: dict[str, set[str]] = defaultdict(set)
    for topic in ("/tf_static", "/tf"):
        for _, m in log.messages.get(topic, []):
            for ts in m.transforms:
                out[ts.child_frame_id].add(ts.header.frame_id)
    return out


def urdf_links(text: str) -> set[str]:
    """Link names of URDF text, parsed with xml.etree (independent of hri_tools)."""
    root = ET.fromstring(text)
    assert root.tag == "robot"
    return {el.attrib["name"] for el in root.findall("link")}


def edges_at(log: McapLog, t_ns: int) -> dict[str, tuple[str, np.ndarray]]:
    """child → (parent, pose in parent): ``/tf_static``, and the ``/tf`` transforms
    stamped exactly ``t_ns``."""
    out: dict[str, tuple[str, np.ndarray]] = {}
    for _, m in log.messages.get("/tf_static", []):
        for ts in m.transforms:
            out[ts.child_frame_id] = (ts.header.frame_id, transform(ts))
    for _, m in log.messages.get("/tf", []):
        for ts in m.transforms:
            if stamp_ns(ts.header) == t_ns:
                out[ts.child_frame_id] = (ts.header.frame_id, transform(ts))
    return out


def pose_in(edges: dict[str, tuple[str, np.ndarray]], frame: str, root: str) -> np.ndarray:
    """Pose of ``frame`` in ``root``: the chain of ``edges`` composed from the root down."""
    T = np.eye(4)
    f = frame
    while f != root:
        assert f in edges, f"{frame}: no path to {root} (stuck at {f})"
        parent, P = edges[f]
        T = P @ T
        f = parent
    return T
