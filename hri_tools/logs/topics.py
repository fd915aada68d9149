"""What a topic of a log is: its channels merged, its type, and how its messages decode.

A topic may be written on several channels (``mcap convert`` writes one per ROS 1
publisher); :func:`topic_table` merges them by name. :func:`decode_checked` decodes
a message of a known type and checks its values (:mod:`validate`), for the reader
and ``hri doctor`` alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from hri_tools.logs import cdr_decode as dec
from hri_tools.logs import schemas as sch
from hri_tools.logs import validate as val

if TYPE_CHECKING:
    from mcap.records import Channel, Schema

DECODERS: dict[str, Any] = {
    sch.IMAGE: dec.image,
    sch.CAMERA_INFO: dec.camera_info,
    sch.JOINT_STATE: dec.joint_state,
    sch.TF_MESSAGE: dec.tf_message,
    sch.POSE_STAMPED: dec.pose_stamped,
    sch.POSE_ARRAY: dec.pose_array,
    sch.POINT_CLOUD2: dec.point_cloud2,
    sch.TARGET_OBSERVATION: dec.target_observation,
}
#: the value checks of each type (poses and transforms are checked while decoding)
CHECKS: dict[str, Any] = {
    sch.IMAGE: val.image,
    sch.CAMERA_INFO: val.camera_info,
    sch.JOINT_STATE: val.joint_state,
    sch.POINT_CLOUD2: val.point_cloud,
}
#: topics whose images must be depth (little-endian 16-bit)
DEPTH_TOPICS = (sch.DEPTH_TOPIC,)


def normalize_type(name: str) -> str:
    """``pkg/Type`` -> ``pkg/msg/Type`` (ROS 1 style names in foreign logs)."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def decode_checked(type_name: str, topic: str, data: Any, **kwargs: Any) -> Any:
    """Decode ``data`` as ``type_name`` and check its values (:mod:`validate`); raises
    CdrError or validate.BadValueError."""
    msg = DECODERS[type_name](data, **kwargs)
    check = val.depth if type_name == sch.IMAGE and topic in DEPTH_TOPICS else \
        CHECKS.get(type_name)
    if check is not None:
        check(msg)
    return msg


@dataclass(frozen=True)
class TopicInfo:
    """One topic: its type and encodings, and the channels it is written on.

    ``channel_ids`` and ``channel_counts`` list every channel of the topic (a ROS 1
    bag converted by ``mcap convert`` has one per publisher); ``count`` is their sum.
    ``conflict`` says why the channels cannot be read as one topic ('' when they can).
    """

    topic: str
    type: str
    channel_ids: tuple[int, ...]
    channel_counts: tuple[int, ...]
    count: int
    message_encoding: str
    schema_encoding: str
    conflict: str = ""


def topic_table(channels: dict[int, Channel], schemas: dict[int, Schema],
                counts: dict[int, int]) -> dict[str, TopicInfo]:
    """The topics of ``channels`` (ids merged by topic name), with message counts."""
    by_topic: dict[str, list[Channel]] = {}
    for cid in sorted(channels):
        by_topic.setdefault(channels[cid].topic, []).append(channels[cid])
    out = {}
    for name, chs in by_topic.items():
        kinds = set()
        for ch in chs:
            sc = schemas.get(ch.schema_id)
            kinds.add((normalize_type(sc.name) if sc else "", ch.message_encoding,
                       sc.encoding if sc else ""))
        type_name, menc, senc = sorted(kinds)[0]
        conflict = "" if len(kinds) == 1 else \
            f"its {len(chs)} channels differ in type or encoding ({sorted(kinds)})"
        ids = tuple(ch.id for ch in chs)
        n = tuple(int(counts.get(c, 0)) for c in ids)
        out[name] = TopicInfo(name, type_name, ids, n, sum(n), menc, senc, conflict)
    return out
