"""The metrics schema (hri_tools/replay/metrics.schema.json): the metrics.json of
``hri replay`` (one run, --compare) and ``hri simulate`` (one run, --compare) and the
summary over many logs validate with the ``jsonschema`` library; documents that break
the rules (a NaN or Infinity token, an unlabelled list, a null without its reason, an
old key, another version) do not; ``task_completed`` and ``options.task`` mean one
thing in replay and simulate."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest

from hri_tools.config import Config, from_dict
from hri_tools.replay.metrics_common import HEADLINE, SCHEMA_VERSION, task_completed
from hri_tools.replay.metrics_schema import SCHEMA_PATH, MetricsSchemaError, validate
from hri_tools.replay.report import ReplayJob, run_job, summary_document
from hri_tools.replay.run import ReplayOptions
from hri_tools.replay.sim_report import simulate

SCHEMA = json.loads(SCHEMA_PATH.read_text())
#: keys of the old metrics.json, each renamed (issue 18): none may come back
OLD_KEYS = {"min_link_clearance", "min_link_distance", "ground_truth_min_distance",
            "truth_min_robot_obstacle", "position_error", "orientation_error", "replayed_s",
            "simulated_s", "dt", "hz", "min_ee_obstacle_distance", "joint_limit_margin",
            "local_minimum_error"}


def _check(doc: Any) -> None:
    """Validate with the jsonschema library directly (the reference), and through
    the project's validate()."""
    jsonschema.Draft202012Validator(SCHEMA).validate(doc)
    validate(doc)


def _keys(x: Any) -> set[str]:
    if isinstance(x, dict):
        return set(x) | set().union(*(_keys(v) for v in x.values()))
    if isinstance(x, list):
        return set().union(*(_keys(v) for v in x)) if x else set()
    return set()


def _no_nan(x: Any) -> None:
    if isinstance(x, float):
        assert math.isfinite(x)
    elif isinstance(x, dict):
        for k, v in x.items():
            _no_nan(v)
            if v is None and not k.endswith(("_null_reason",)) and f"{k}_null_reason" in x:
                assert x[f"{k}_null_reason"]
    elif isinstance(x, list):
        for v in x:
            _no_nan(v)


@pytest.fixture(scope="module")
def replay_docs(closed_loop_log: Path, tmp_path_factory) -> dict[str, dict[str, Any]]:
    """metrics.json of one replay and of a --compare replay (figures and mcap off)."""
    out = {}
    for name, compare in (("single", None), ("compare", "avoidance")):
        d = tmp_path_factory.mktemp(name)
        run_job(ReplayJob(str(closed_loop_log), str(d), Config(), ReplayOptions(), compare,
                          figures=False, mcap=False))
        out[name] = json.loads((d / "metrics.json").read_text())
    return out


@pytest.fixture(scope="module")
def sim_docs(tmp_path_factory) -> dict[str, dict[str, Any]]:
    out = {}
    for name, scenario, mode in (("single", "sim1", "avoidance"),
                                 ("compare", "sim3", "compare")):
        d = tmp_path_factory.mktemp(f"sim-{name}")
        simulate(scenario, d, mode=mode, duration=0.4, figures=False)
        out[name] = json.loads((d / "metrics.json").read_text())
    return out


def test_the_schema_is_a_valid_draft_2020_12_schema():
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$defs"]["metrics"]["properties"]["schema_version"]["const"] == SCHEMA_VERSION


@pytest.mark.parametrize("which", ["single", "compare"])
def test_replay_metrics_validate(replay_docs, which):
    doc = replay_docs[which]
    _check(doc)
    _no_nan(doc)
    assert doc["command"] == "replay" and doc["schema_version"] == SCHEMA_VERSION
    assert not (_keys(doc) & OLD_KEYS), _keys(doc) & OLD_KEYS
    for run in doc["runs"].values():
        assert run["options"]["method"] == Config().filter.method  # resolved, not null
        assert "ground_truth" not in run  # the true distances: true_min_*
        assert run["true_min_robot_obstacle_distance_m"] is not None  # a sim log: truth


def test_replay_compare_has_named_fields_and_the_difference(replay_docs):
    doc = replay_docs["compare"]
    c = doc["comparison"]
    a, b = doc["runs"]["avoidance"], doc["runs"]["no_avoidance"]
    assert set(c["with_avoidance"]) >= set(HEADLINE)
    for key in HEADLINE:
        assert c["with_avoidance"][key] == a[key] and c["without_avoidance"][key] == b[key]
    d = c["difference"]["true_min_robot_obstacle_distance_m"]
    assert d == pytest.approx(a["true_min_robot_obstacle_distance_m"]
                              - b["true_min_robot_obstacle_distance_m"], abs=1e-12)
    assert not any(isinstance(v, list) for v in c["with_avoidance"].values())
    assert doc["claims"]  # exp1 with and without avoidance: the claims on the new keys


@pytest.mark.parametrize("which", ["single", "compare"])
def test_simulate_metrics_validate(sim_docs, which):
    doc = sim_docs[which]
    _check(doc)
    _no_nan(doc)
    assert doc["command"] == "simulate" and not (_keys(doc) & OLD_KEYS)
    for run in doc["runs"].values():  # what only a log has: null, with its reason
        for key in ("frames", "extrinsics", "true_min_robot_obstacle_distance_m"):
            assert run[key] is None and run[f"{key}_null_reason"]
        assert run["options"]["method"] is None and run["options"]["method_null_reason"]
        assert run["true_min_chain_obstacle_distance_m"] > 0
    assert doc["log"] is None and doc["log_null_reason"]


def test_the_same_names_in_replay_and_simulate(replay_docs, sim_docs):
    r = replay_docs["compare"]["runs"]["avoidance"]
    s = sim_docs["compare"]["runs"]["avoidance"]
    fields = {k for k in s if not k.endswith("_null_reason")} - {"plant_scaled_cycles"}
    assert fields <= set(r)  # every field a simulation writes, a replay writes too
    assert set(r["series"]) == set(s["series"])


def test_the_method_comes_from_the_configuration(closed_loop_log, tmp_path):
    cfg = from_dict({"filter": {"method": "ellipsoids"}})
    run_job(ReplayJob(str(closed_loop_log), str(tmp_path), cfg, ReplayOptions(end=0.2),
                      figures=False, mcap=False))
    doc = json.loads((tmp_path / "metrics.json").read_text())
    _check(doc)
    assert doc["runs"]["replay"]["options"]["method"] == "ellipsoids"


def test_the_summary_validates(replay_docs):
    runs = replay_docs["compare"]["runs"]
    from hri_tools.replay.report import _headline

    results = [{"log": "/x/exp1.mcap", "out_dir": "/o/exp1",
                "runs": {n: _headline(m) for n, m in runs.items()}}]
    doc = summary_document(results)
    _check(doc)
    assert [r["run"] for r in doc["rows"]] == ["avoidance", "no_avoidance"]
    assert {c["name"] for c in doc["columns"]} >= set(HEADLINE)


def _broken(doc: dict[str, Any]) -> dict[str, tuple[Any, str]]:
    """Documents that break one rule each, and the field the error must name."""
    out: dict[str, tuple[Any, str]] = {}

    def case(name: str, field: str, change) -> None:
        d = copy.deepcopy(doc)
        change(d)
        out[name] = (d, field)

    run = "runs.avoidance"
    case("nan as a string", run,
         lambda d: d["runs"]["avoidance"].__setitem__("min_link_eta_m", "NaN"))
    case("null without reason", run,
         lambda d: (d["runs"]["avoidance"].__setitem__("min_link_eta_m", None),
                    d["runs"]["avoidance"].pop("min_link_eta_m_null_reason", None)))
    case("unlabelled list", "comparison",
         lambda d: d["comparison"].__setitem__("min_link_eta_m", [0.1, 0.2]))
    case("old key", run, lambda d: d["runs"]["avoidance"].__setitem__(
        "min_link_clearance", {"value": 0.1}))
    case("unit missing", run, lambda d: d["runs"]["avoidance"].__setitem__(
        "duration", d["runs"]["avoidance"].pop("duration_s")))
    case("other version", "schema_version", lambda d: d.__setitem__("schema_version", 2))
    case("negative distance error", run, lambda d: d["runs"]["avoidance"].__setitem__(
        "position_error_max_m", -1.0))
    case("unknown command", "command", lambda d: d.__setitem__("command", "filter"))
    return out


def test_an_invalid_document_fails(replay_docs):
    doc = replay_docs["compare"]
    for name, (bad, field) in _broken(doc).items():
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.Draft202012Validator(SCHEMA).validate(bad)
        with pytest.raises(MetricsSchemaError) as err:
            validate(bad, "m.json")
        assert err.value.path == "m.json", name
        assert err.value.field.startswith("$"), name
        assert field.split(".")[0] in err.value.field or field == "schema_version", \
            (name, err.value.field)


#: A NaN or an infinity where a number belongs, each as its JSON token in the file.
NON_FINITE = [("NaN", ("runs", "avoidance", "position_error_max_m")),
              ("Infinity", ("runs", "avoidance", "min_link_eta_m")),
              ("-Infinity", ("comparison", "difference", "regulating_s")),
              ("NaN", ("runs", "no_avoidance", "series", "t_s", 3))]


def _path(keys: tuple[str | int, ...]) -> str:
    return "$" + "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in keys)


@pytest.mark.parametrize(("tok", "keys"), NON_FINITE,
                         ids=[f"{t}-{'.'.join(map(str, k))}" for t, k in NON_FINITE])
def test_a_nan_or_infinity_token_fails(replay_docs, tok, keys):
    """A literal token in the file (what json.loads turns into a float), not the
    string "NaN": the jsonschema library alone accepts it; validate() does not."""
    doc = copy.deepcopy(replay_docs["compare"])
    *parents, last = keys
    holder = doc
    for k in parents:
        holder = holder[k]
    holder[last] = float(tok.replace("Infinity", "inf"))
    text = json.dumps(doc)
    assert f": {tok}" in text or f", {tok}" in text or f"[{tok}" in text  # the bare token
    parsed = json.loads(text)
    jsonschema.Draft202012Validator(SCHEMA).validate(parsed)  # why validate() walks first
    with pytest.raises(MetricsSchemaError) as err:
        validate(parsed, "m.json")
    assert err.value.field == _path(keys) and err.value.path == "m.json"
    assert err.value.reason.startswith(f"{tok} is not strict JSON")
    assert len(str(err.value).splitlines()) == 1


def test_task_completed_has_one_rule():
    e = np.array([0.05, 0.02, 0.009])
    assert task_completed(task_type="regulation", e_p=e, reached=0, count=0, stopped=None)
    assert task_completed(task_type="circle", e_p=e, reached=0, count=0, stopped="")
    assert not task_completed(task_type="circle", e_p=e[:2], reached=0, count=0, stopped=None)
    assert not task_completed(task_type="circle", e_p=np.zeros(0), reached=0, count=0,
                              stopped=None)
    assert not task_completed(task_type="regulation", e_p=np.array([0.01]), reached=0,
                              count=0, stopped=None)  # 1 cm exactly: not below it
    assert not task_completed(task_type="regulation", e_p=e, reached=0, count=0,
                              stopped="manipulability below its threshold")
    assert task_completed(task_type="waypoints", e_p=e[:1], reached=4, count=4, stopped=None)
    assert not task_completed(task_type="waypoints", e_p=e, reached=3, count=4, stopped=None)


def _rule(run: dict[str, Any]) -> bool:
    """task_completed recomputed from a run's own metrics (the documented rule)."""
    if run["stopped"]:
        return False
    if run["task"]["type"] == "waypoints":
        return run["waypoints"]["reached"] == run["waypoints"]["count"]
    return run["position_error_final_m"] is not None and run["position_error_final_m"] < 0.01


def test_task_completed_and_options_task_mean_one_thing(replay_docs, sim_docs):
    runs = [*replay_docs["compare"]["runs"].values(), *sim_docs["compare"]["runs"].values(),
            *sim_docs["single"]["runs"].values()]
    assert {r["task"]["type"] for r in runs} >= {"regulation", "circle", "waypoints"}
    for run in runs:
        assert run["task_completed"] is _rule(run)
        if run["task_completed"] and run["task"]["type"] != "waypoints":
            assert all(r["recovered_after_s"] is not None for r in run["recoveries"])
    for run in replay_docs["compare"]["runs"].values():  # the option, as given
        assert run["options"]["task"] == ReplayOptions().task == "auto"
    for run in sim_docs["compare"]["runs"].values():  # simulate has no --task
        assert run["options"]["task"] is None and "--task" in run["options"]["task_null_reason"]
    bad = copy.deepcopy(sim_docs["single"])
    del next(iter(bad["runs"].values()))["options"]["task_null_reason"]
    with pytest.raises(MetricsSchemaError, match="task_null_reason"):
        validate(bad)


def test_compare_methods_validates_with_each_method_named(closed_loop_log, tmp_path):
    run_job(ReplayJob(str(closed_loop_log), str(tmp_path), Config(), ReplayOptions(end=0.3),
                      "methods", figures=False, mcap=False))
    doc = json.loads((tmp_path / "metrics.json").read_text())
    _check(doc)
    assert {n: r["options"]["method"] for n, r in doc["runs"].items()} == {
        m: m for m in ("spheres", "cylinders", "ellipsoids")}
    assert "comparison" not in doc  # with / without avoidance only
