"""The Foxglove layouts shipped in ``docs/``, built with foxglove-sdk's
:mod:`foxglove.layouts` (layout format version 1), one per shape of ``replay.mcap``
(docs/replay.md, Foxglove):

- ``docs/foxglove-layout.json``: ``hri replay LOG --compare`` (runs ``avoidance`` and
  ``no_avoidance``: topics ``/avoidance/...``, frames ``avoidance/<link>`` under
  ``world``);
- ``docs/foxglove-layout-single.json``: one run, ``hri replay LOG`` (topics
  ``/replay/...`` and ``/joint_states``, frames the URDF's links, no prefix).

Each has a 3D panel (the grid; the robot(s) from ``/robot_description``, one URDF layer
per run with the run's frame prefix, the runs after the first translucent; the obstacle
clouds and end-effector paths; display frame ``world``, or the robot's root link for
one run), a Plot of the distances against ρ and η_lim, a State Transitions panel of the
first run's status flags and a Plot of its commanded joint velocities, one series per
joint of the controlled chain, labelled with the joint's name. The topic names are
:func:`~hri_tools.replay.output.run_topics`'s. The shipped files are for the bundled
DIA10 stand-in (its ``arm_left`` chain's eight joints, root ``base_link``); for another
robot, or ``--compare methods``, write one with
``.venv/bin/python -m hri_tools.replay.foxglove_layout OUT.json [--single | --runs
spheres,cylinders,ellipsoids] [--config F]`` (the robot and chain of the configuration
``F``). Regenerate the shipped ones with ``.venv/bin/python -m
hri_tools.replay.foxglove_layout --shipped``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from hri_tools.replay.output import WORLD_FRAME, run_topics

#: The runs of ``--compare`` (avoidance) and the name of the only run of a replay.
RUNS = ("avoidance", "no_avoidance")
SINGLE = ("replay",)
#: The shipped files (in docs/) and the runs each is for.
SHIPPED = {"foxglove-layout.json": RUNS, "foxglove-layout-single.json": SINGLE}
#: the status flags shown, in the State Transitions panel's order
FLAGS = ("ee_obstacle", "link_obstacle", "regulating", "direction_changed", "velocity_scaled",
         "joint_bound", "near_joint_limit")


def stand_in_chain() -> tuple[tuple[str, ...], str]:
    """(joint names of the controlled chain, root link) of the bundled stand-in under
    the default configuration (``arm_left``: the torso and seven arm joints)."""
    from hri_tools.config import RobotConfig
    from hri_tools.robot import load_robot

    config = RobotConfig()
    model = load_robot(config)
    return tuple(model.chain(config.controlled_chain).joint_names), model.root


def layout_json(runs: Sequence[str] = RUNS, *, joint_names: Sequence[str] | None = None,
                root: str | None = None) -> str:
    """The layout for a ``replay.mcap`` of ``runs`` (one name: a single run, topics
    ``/replay/...`` and no frame prefix; several: ``--compare``'s run names), as
    pretty-printed JSON text (deterministic). ``joint_names``: the controlled chain's
    joints, in ``qdot_cmd`` order (``ControlStatus.joint_names``); ``root``: the robot's
    root link (display frame of a single run). Both default to the stand-in's
    (:func:`stand_in_chain`)."""
    import foxglove.layouts as fl

    if not runs or len(set(runs)) != len(runs):
        raise ValueError(f"runs {tuple(runs)!r}: one or more distinct run names")
    if joint_names is None or root is None:
        names, base = stand_in_chain()
        joint_names = names if joint_names is None else joint_names
        root = base if root is None else root
    single = len(runs) == 1
    topics_of = {run: run_topics(run, single) for run in runs}
    layers: dict[str, object] = {
        "grid": fl.BaseRendererGridLayerSettings(instance_id="grid", order=0, visible=True)}
    topics: dict[str, object] = {}

    def named(text: str, run: str) -> str:
        return text if single else f"{text} ({run.replace('_', ' ')})"

    for i, run in enumerate(runs):
        tp = topics_of[run]
        layers[f"urdf-{run}"] = fl.BaseRendererUrdfLayerSettings(
            instance_id=f"urdf-{run}", label=named("robot", run), order=i + 1,
            source_type="topic", topic="/robot_description", frame_prefix=tp.frame_prefix,
            display_mode="auto", opacity=1.0 if i == 0 else 0.35, visible=True)
        topics[tp.obstacles] = fl.BaseRendererPointCloudTopicSettings(
            visible=i == 0, point_size=4, color_mode="flat", flat_color="#ff8c00ff")
        topics[tp.removed] = fl.BaseRendererPointCloudTopicSettings(
            visible=False, point_size=2, color_mode="flat", flat_color="#2860dcff")
        topics[tp.ee_path] = fl.BaseRendererPointCloudTopicSettings(
            visible=True, point_size=3, color_mode="flat",
            flat_color="#22aa22ff" if i == 0 else "#aa2222ff")
    three = fl.ThreeDeePanel(
        title="robot among the points" if single else "robots among the points",
        config=fl.ThreeDeeConfig(follow_tf=root if single else WORLD_FRAME,
                                 follow_mode="follow-none", layers=layers, topics=topics))

    def series(value: str, label: str) -> fl.PlotSeries:
        return fl.PlotSeries(value=value, label=label, enabled=True,
                             timestamp_method="receiveTime")

    first = topics_of[runs[0]].control_status
    paths = [series(f"{topics_of[run].control_status}.{field}", named(label, run))
             for field, label in (("d_ee_cloud_m", "EE-obstacle, cloud"),
                                  ("d_min_cloud_m", "link clearance, cloud"),
                                  ("d_min_truth_m", "robot-obstacle, truth"))
             for run in runs]
    distances = fl.PlotPanel(title="distances (m) vs ρ and η_lim", config=fl.PlotConfig(
        paths=[*paths, series(f"{first}.rho_m", "ρ"), series(f"{first}.eta_lim_m", "η_lim")],
        y_axis_label="m", show_legend=True, legend_display="top"))
    states = fl.StateTransitionsPanel(
        title=named("status flags", runs[0]), config=fl.StateTransitionsConfig(paths=[
            fl.StateTransitionsSeries(value=f"{first}.{f}", label=f.replace("_", " "),
                                      timestamp_method="receiveTime") for f in FLAGS]))
    qdot = fl.PlotPanel(
        title=named("commanded joint velocities qdot_cmd (rad/s)", runs[0]),
        config=fl.PlotConfig(paths=[series(f"{first}.qdot_cmd[{k}]", name)
                                    for k, name in enumerate(joint_names)],
                             y_axis_label="rad/s", show_legend=True))
    right = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=2, content=distances), fl.SplitItem(proportion=1, content=states),
        fl.SplitItem(proportion=1, content=qdot)])
    layout = fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=three), fl.SplitItem(proportion=2, content=right)]))
    return json.dumps(json.loads(layout.to_json()), indent=2, ensure_ascii=False) + "\n"


def _main(argv: Sequence[str] | None = None) -> None:
    """``python -m hri_tools.replay.foxglove_layout``: see the module docstring."""
    from hri_tools.atomic import write_text

    p = argparse.ArgumentParser(prog="python -m hri_tools.replay.foxglove_layout")
    p.add_argument("out", nargs="?", help="the layout file to write")
    p.add_argument("--single", action="store_true", help="for a replay of one run")
    p.add_argument("--runs", help="comma-separated run names (default: the --compare pair)")
    p.add_argument("--config", help="configuration whose robot and controlled chain to use")
    p.add_argument("--shipped", action="store_true", help="rewrite the files in docs/")
    a = p.parse_args(argv)
    if a.shipped:
        docs = Path(__file__).resolve().parents[2] / "docs"
        for name, runs in SHIPPED.items():
            write_text(docs / name, layout_json(runs))
        return
    if a.out is None:
        p.error("OUT or --shipped")
    runs = SINGLE if a.single else tuple(a.runs.split(",")) if a.runs else RUNS
    joint_names = root = None
    if a.config is not None:
        from hri_tools import config as cfg
        from hri_tools.robot import load_robot

        c = cfg.load(a.config)
        model = load_robot(c.robot)
        joint_names, root = model.chain(c.robot.controlled_chain).joint_names, model.root
    write_text(Path(a.out), layout_json(runs, joint_names=joint_names, root=root))


if __name__ == "__main__":
    _main()
