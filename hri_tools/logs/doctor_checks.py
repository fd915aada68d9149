"""The content checks of ``hri doctor``: decoding, values, stamps, image encodings,
camera_info, labels, joint names and coverage, metadata (one pass's findings in,
checks out; :mod:`doctor` runs the pass)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from mcap.records import Metadata

from hri_tools.logs import schemas as sch
from hri_tools.logs.images import DEPTH_ENCODINGS
from hri_tools.logs.interpolate import JointTrajectory
from hri_tools.logs.topics import DECODERS

if TYPE_CHECKING:
    from hri_tools.logs.doctor import DoctorReport, TopicFindings

PASSED, WARNED, FAILED = "passed", "warned", "failed"
EXPECTED_ENCODINGS = {sch.DEPTH_TOPIC: DEPTH_ENCODINGS, sch.GT_LABELS_TOPIC: ("16UC1",),
                      sch.RGB_TOPIC: ("rgb8", "bgr8")}
#: image topics that have no camera_info of their own (aligned with the depth image)
NO_CAMERA_INFO = (sch.GT_LABELS_TOPIC,)


def ranges(items: list[str], limit: int = 4) -> str:
    """The first ``limit`` items, and how many more."""
    return ", ".join(items[:limit]) + (f" (+{len(items) - limit} more)" if len(items) > limit
                                        else "")


def content_checks(report: DoctorReport, by_topic: dict[str, TopicFindings], tolerance_ns: int,
                   *, model: Any = None) -> None:
    """Add the checks on what the pass found per topic to ``report``: decoding, values,
    monotonic stamps, image encodings, camera_info, labels aligned, then
    :func:`_joint_checks` (``tolerance_ns``: joint coverage tolerance, ns; ``model``:
    the robot the log is of, a :class:`~hri_tools.robot.RobotModel`; None: the
    bundled DIA10 stand-in)."""
    unknown = [f"{t.topic} ({t.type or 'no schema'})" for t in by_topic.values()
               if t.type not in DECODERS or t.message_encoding != "cdr"]
    errors = [f"{t.topic}: {t.decode_errors} ({t.first_error})"
              for t in by_topic.values() if t.decode_errors]
    if errors:
        report.add("decoding", FAILED, "messages that do not decode: " + ranges(errors))
    elif unknown:
        report.add("decoding", WARNED, "topics of types hri does not decode: " + ranges(unknown))
    else:
        report.add("decoding", PASSED, "every message decodes as its schema")
    values = [f"{t.topic}: {t.value_errors} ({t.first_value_error})"
              for t in by_topic.values() if t.value_errors]
    if values:
        report.add("values", FAILED, "values not finite or out of range: " + ranges(values))
    else:
        report.add("values", PASSED, "every value finite and within its range")
    backwards = []
    for t in by_topic.values():
        stamps = np.asarray(t.sorted_stamps(), dtype=np.int64)
        n = int(np.sum(np.diff(stamps) < 0)) if len(stamps) else 0
        if n:
            backwards.append(f"{t.topic} ({n}x)")
    if backwards:
        report.add("monotonic stamps", FAILED, "header stamps go backwards on "
                   + ranges(backwards))
    else:
        late = [t.topic for t in by_topic.values() if t.log_backwards and len(t.channels) == 1]
        if late:
            report.add("monotonic stamps", WARNED, "stamps monotonic; log times out of order "
                       "on " + ranges(late))
        else:
            report.add("monotonic stamps", PASSED, "header stamps never go backwards")
    images = {n: t for n, t in by_topic.items() if t.type == sch.IMAGE}
    bad_enc = []
    for name, t in images.items():
        allowed = EXPECTED_ENCODINGS.get(name)
        for enc in sorted(t.encodings):
            if enc not in sch.IMAGE_ENCODINGS:
                bad_enc.append(f"{name}: unknown encoding {enc!r}")
            elif allowed is not None and enc not in allowed:
                bad_enc.append(f"{name}: {enc!r}, expected {'/'.join(allowed)}")
    if bad_enc:
        report.add("encodings", FAILED, ranges(bad_enc))
    elif images:
        report.add("encodings", PASSED, ", ".join(f"{n} {'/'.join(sorted(t.encodings))}"
                                                  for n, t in sorted(images.items())))
    missing, size_mismatch = [], []
    for name, t in images.items():
        if name in NO_CAMERA_INFO:
            continue
        info = by_topic.get(sch.camera_info_topic(name))
        if info is None or info.type != sch.CAMERA_INFO or info.count == 0:
            missing.append(f"{name} (no {sch.camera_info_topic(name)})")
        elif t.sizes and info.sizes and t.sizes != info.sizes:
            size_mismatch.append(f"{name} {sorted(t.sizes)} vs camera_info {sorted(info.sizes)}")
    if missing:
        report.add("camera_info", FAILED, "image topics without camera_info: "
                   + ranges(missing))
    elif size_mismatch:
        report.add("camera_info", FAILED, "image size differs from camera_info: "
                   + ranges(size_mismatch))
    elif images:
        report.add("camera_info", PASSED, "every image topic has a matching camera_info")
    labels, depth = by_topic.get(sch.GT_LABELS_TOPIC), by_topic.get(sch.DEPTH_TOPIC)
    if labels is not None and depth is not None:
        if labels.sizes != depth.sizes:
            report.add("labels aligned", FAILED, f"label size {sorted(labels.sizes)} differs "
                       f"from depth {sorted(depth.sizes)}")
        elif not set(labels.sorted_stamps()) <= set(depth.sorted_stamps()):
            report.add("labels aligned", WARNED, "some label images have no depth frame of "
                       "the same stamp")
        else:
            report.add("labels aligned", PASSED, "label images match depth size and stamps")
    _joint_checks(report, by_topic, tolerance_ns, model)


def _joint_checks(report: DoctorReport, by_topic: dict[str, TopicFindings], tolerance_ns: int,
                  model: Any = None) -> None:
    """Add the joint-state checks to ``report``: names consistent per topic (and the
    URDF's, when the robot model loads; else a warning says the comparison was
    skipped), and every depth frame having joint states within ``tolerance_ns`` (ns)
    on both sides."""
    js = [t for t in by_topic.values() if t.type == sch.JOINT_STATE]
    urdf: list[str] = []
    stand_in = model is None  # no --config: the bundled stand-in is loaded below
    robot = "the DIA10 stand-in" if stand_in else \
        f"the robot of {Path(model.config.urdf).name}" if model.config.urdf else "the robot"
    if js and model is not None:
        urdf = list(model.joint_names)
    elif js:
        try:
            from hri_tools.robot import load_robot

            model = load_robot()
            urdf = list(model.joint_names)
        except Exception as exc:  # the robot model is optional: say it was not compared
            report.add("joint names (URDF)", WARNED, "not compared with the URDF: robot "
                       f"model unavailable ({type(exc).__name__}: {str(exc)[:80]})")
    for t in js:
        name = t.topic
        dup = [n for n in t.names if len(set(n)) != len(n)]
        if len(t.names) > 1 or dup:
            report.add(f"joint names {name}", FAILED, f"{len(t.names)} different name lists"
                       + (" (duplicate names)" if dup else ""))
            continue
        names = next(iter(t.names), ())
        if urdf and list(names) != urdf:
            report.add(f"joint names {name}", WARNED, f"{len(names)} joints, consistent, but "
                       f"not the {len(urdf)} joints of {robot} in URDF order"
                       + (" (give its --config)" if stand_in else ""))
        else:
            report.add(f"joint names {name}", PASSED, f"{len(names)} joints, same in every "
                       "message")
        if model is not None and set(urdf) <= set(names):
            _joint_bounds_check(report, t, model)
    depth = by_topic.get(sch.DEPTH_TOPIC)
    joints = by_topic.get(sch.JOINT_STATES_TOPIC)
    if depth is None or not depth.stamps:
        return
    if joints is None or not joints.stamps:
        report.add("joint coverage", WARNED, "no joint states: depth frames cannot be matched")
        return
    s = np.sort(np.asarray(joints.sorted_stamps(), dtype=np.int64))
    traj = JointTrajectory(sch.JOINT_STATES_TOPIC, (), s, np.zeros((len(s), 0)), None)
    _, ok = traj.at_many(np.asarray(depth.sorted_stamps(), dtype=np.int64), tolerance_ns)
    n_bad = int(np.sum(~ok))
    tol = f"{tolerance_ns / 1e6:g} ms"
    if n_bad:
        report.add("joint coverage", WARNED, f"{n_bad} of {len(ok)} depth frames have no joint "
                   f"state within {tol} on both sides (reported unmatched)")
    else:
        report.add("joint coverage", PASSED, f"every depth frame has joint states within {tol}")


def _joint_bounds_check(report: DoctorReport, t: TopicFindings, model: Any) -> None:
    """Fail ``joint values (URDF)`` when a logged joint value lies beyond the sane bound
    of the URDF limits that ``hri filter`` and ``hri replay`` refuse
    (:func:`hri_tools.robot.limits.sane_bounds`)."""
    from hri_tools.robot.limits import sane_bounds

    lo, hi = sane_bounds(model.lower, model.upper)
    for i, joint in enumerate(model.joint_names):
        qmin, qmax = t.q_min.get(joint, 0.0), t.q_max.get(joint, 0.0)
        if qmin < lo[i] or qmax > hi[i]:
            value, bound = (qmin, lo[i]) if qmin < lo[i] else (qmax, hi[i])
            report.add("joint values (URDF)", FAILED, f"{t.topic}: joint {joint} = "
                       f"{value:.6g} is beyond the URDF limits (accepted up to {bound:.6g})")
            return
    report.add("joint values (URDF)", PASSED, f"{t.topic}: every joint within the URDF "
               "limits' sane bound")


def metadata_check(report: DoctorReport, metadata: list[Metadata]) -> None:
    """Add the metadata check to ``report``: an ``hri`` record with ``format_version``,
    and a recording status of ``complete`` (if any)."""
    meta: dict[str, dict[str, str]] = {}
    for m in metadata:
        meta.setdefault(m.name, {}).update(m.metadata)
    hri = meta.get(sch.METADATA_NAME)
    status = meta.get(sch.STATUS_METADATA_NAME, {}).get("status")
    if hri is None or "format_version" not in hri:
        report.add("metadata", WARNED, "no 'hri' metadata record with format_version")
    elif status not in (None, "complete"):
        report.add("metadata", WARNED, f"recording status {status!r}")
    else:
        report.add("metadata", PASSED, f"format_version {hri['format_version']}, "
                   f"source {hri.get('source', '?')}")
