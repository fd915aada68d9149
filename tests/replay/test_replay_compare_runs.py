"""hri compare's library (replay/compare_runs.py): two output folders, the numbers
A, B, B − A and B / A recomputed here from the two metrics.json, the settings that
differ, the figure, and every bad input as its own error."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from hri_tools.replay.compare_runs import CompareError, compare_runs, plot_differences
from hri_tools.replay.metrics_common import HEADLINE
from hri_tools.replay.metrics_schema import MetricsSchemaError
from hri_tools.replay.sim_report import simulate


@pytest.fixture(scope="module")
def dirs(tmp_path_factory) -> tuple[Path, Path]:
    """sim3 with and without avoidance on the closed-form plant (A) and on the
    kinematic plant (B): two configurations of one scenario."""
    a = tmp_path_factory.mktemp("a") / "inner"
    b = tmp_path_factory.mktemp("b") / "kinematic"
    simulate("sim3", a, mode="compare", duration=0.4, figures=False)
    simulate("sim3", b, mode="compare", duration=0.4, figures=False, plant="kinematic")
    return a, b


def test_each_headline_number_as_a_b_difference_and_ratio(dirs):
    a, b = dirs
    result, _, _ = compare_runs(a, b)
    assert [(p.run_a, p.run_b) for p in result.pairs] == [("avoidance", "avoidance"),
                                                          ("no_avoidance", "no_avoidance")]
    ma = json.loads((a / "metrics.json").read_text())["runs"]["avoidance"]
    mb = json.loads((b / "metrics.json").read_text())["runs"]["avoidance"]
    got = {f.field: f for f in result.pairs[0].fields}
    assert list(got) == list(HEADLINE)
    for key, f in got.items():
        assert (f.a, f.b) == (ma[key], mb[key])
        if isinstance(f.a, bool):
            assert f.difference is None and f.difference_null_reason
        elif f.a is None or f.b is None:
            assert f.difference is None and "not measured in" in f.difference_null_reason
        else:
            assert f.difference == pytest.approx(mb[key] - ma[key], abs=1e-12)
            if ma[key] != 0:
                assert f.ratio == pytest.approx(mb[key] / ma[key], rel=1e-9)
            else:
                assert f.ratio is None and f.ratio_null_reason == "A is 0"
    assert got["position_error_max_m"].difference != 0  # the plants differ
    assert got["true_min_robot_obstacle_distance_m"].a is None  # simulate: chain only


def test_the_settings_that_differ_are_listed(dirs):
    a, b = dirs
    result, _, _ = compare_runs(a, b)
    keys = {(s.run, s.key): (s.a, s.b) for s in result.settings}
    assert keys[("avoidance", "options.plant")] == ("inner_loop", "kinematic")
    assert keys[("no_avoidance", "options.plant")] == ("inner_loop", "kinematic")
    assert not any(k.startswith("options.avoidance") for _, k in keys)  # equal: not listed
    same, _, _ = compare_runs(a, a)
    assert same.settings == []
    assert all(f.difference in (0, 0.0, None) for p in same.pairs for f in p.fields)
    json.dumps(result.to_dict(), allow_nan=False)  # strict JSON


def test_one_run_each_pairs_whatever_the_names(tmp_path):
    one = tmp_path / "one"
    simulate("sim3", one, mode="no_avoidance", duration=0.4, figures=False)
    other = tmp_path / "other"
    simulate("sim3", other, mode="avoidance", duration=0.4, figures=False)
    result, _, _ = compare_runs(one, other)
    assert [(p.run_a, p.run_b) for p in result.pairs] == [("no_avoidance", "avoidance")]
    assert ("no_avoidance/avoidance", "options.avoidance") in {
        (s.run, s.key) for s in result.settings}


def test_the_figure_is_written(dirs, tmp_path):
    a, b = dirs
    result, da, db = compare_runs(a, b)
    path = plot_differences(result, da, db, tmp_path)
    assert path.name == "differences.png" and path.read_bytes()[:4] == b"\x89PNG"


def test_nothing_in_the_figure_is_clipped(dirs, tmp_path, monkeypatch):
    """On its fixed margins, drawn at the PNG resolution, every axes with its tick
    labels (the headline names), labels and title, and the figure title lie inside
    the figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from hri_tools.plotting import PNG_DPI
    from hri_tools.replay import figure_style as fs

    drawn = []
    save = fs.save
    monkeypatch.setattr(fs, "save", lambda fig, *a, **k: (drawn.append(fig), save(fig, *a, **k))[1])
    result, da, db = compare_runs(*dirs)
    plot_differences(result, da, db, tmp_path)
    [fig] = drawn
    assert fig.get_layout_engine() is None
    fig.set_dpi(PNG_DPI)
    renderer = FigureCanvasAgg(fig).get_renderer()
    with fs.style():
        fig.draw(renderer)
    box = fig.bbox
    parts = [*fig.axes, *(t for t in fig.texts if t.get_text())]
    assert len(fig.axes) == 3 * len(result.pairs)
    for part in parts:
        e = part.get_tightbbox(renderer)
        assert e.x0 >= box.x0 - 1 and e.x1 <= box.x1 + 1 and e.y0 >= box.y0 - 1 \
            and e.y1 <= box.y1 + 1, (part, e, box)


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def test_bad_inputs(dirs, tmp_path):
    a, _ = dirs
    with pytest.raises(CompareError, match=r"no metrics\.json") as err:
        compare_runs(a, tmp_path)
    assert err.value.path == str(tmp_path)
    with pytest.raises(CompareError, match="no such folder"):
        compare_runs(a, tmp_path / "absent")
    bad = _copy(a, tmp_path / "bad")
    doc = json.loads((bad / "metrics.json").read_text())
    doc["runs"]["avoidance"]["min_link_eta_m"] = "NaN"
    (bad / "metrics.json").write_text(json.dumps(doc))
    with pytest.raises(MetricsSchemaError) as serr:
        compare_runs(a, bad)
    assert serr.value.field == "$.runs.avoidance.min_link_eta_m"
    doc["schema_version"] = 2
    (bad / "metrics.json").write_text(json.dumps(doc))
    with pytest.raises(CompareError, match="schema version 2"):
        compare_runs(a, bad)
    (bad / "metrics.json").write_text("{not json")
    with pytest.raises(CompareError, match="not JSON"):
        compare_runs(a, bad)


@pytest.mark.parametrize(("tok", "run", "key"), [
    ("NaN", "avoidance", "position_error_max_m"),
    ("Infinity", "no_avoidance", "min_link_eta_m"),
    ("-Infinity", "avoidance", "regulating_s")])
def test_a_nan_or_infinity_token_is_refused(dirs, tmp_path, tok, run, key):
    """A literal token in the file (json.loads accepts it, as a float), not the
    string "NaN": refused when read, naming the field, on either side."""
    a, _ = dirs
    bad = _copy(a, tmp_path / "bad")
    text = (bad / "metrics.json").read_text()
    doc = json.loads(text)
    doc["runs"][run][key] = float(tok.replace("Infinity", "inf"))
    (bad / "metrics.json").write_text(json.dumps(doc, indent=2))
    assert f'"{key}": {tok},' in (bad / "metrics.json").read_text()
    for args in ((a, bad), (bad, a)):
        with pytest.raises(CompareError) as err:
            compare_runs(*args)
        assert err.value.path == str(bad / "metrics.json")
        assert err.value.field == f"$.runs.{run}.{key}"
        assert err.value.reason.startswith(f"{tok} is not strict JSON")


def test_a_summary_or_another_document_is_refused(dirs, tmp_path):
    """A valid summary.json (document: summary) named metrics.json: one error, not
    a KeyError on "runs"."""
    from hri_tools.replay.metrics_schema import validate
    from hri_tools.replay.report import _headline, summary_document

    a, _ = dirs
    runs = json.loads((a / "metrics.json").read_text())["runs"]
    summary = summary_document([{"log": "/x/sim3.mcap", "out_dir": str(a),
                                 "runs": {n: _headline(m) for n, m in runs.items()}}])
    validate(summary)  # a valid document of the schema
    other = tmp_path / "summary"
    other.mkdir()
    (other / "metrics.json").write_text(json.dumps(summary))
    for args in ((a, other), (other, a)):
        with pytest.raises(CompareError, match="document: summary") as err:
            compare_runs(*args)
        assert err.value.field == "$.document"
    (other / "metrics.json").write_text(json.dumps({**summary, "document": "report"}))
    with pytest.raises(CompareError, match="document is 'report', not 'metrics'"):
        compare_runs(a, other)


def test_an_overflowing_ratio_is_null_with_a_reason(dirs, tmp_path):
    a, _ = dirs
    tiny, huge = _copy(a, tmp_path / "tiny"), _copy(a, tmp_path / "huge")
    for d, v in ((tiny, 1e-300), (huge, 1e300)):
        doc = json.loads((d / "metrics.json").read_text())
        doc["runs"]["avoidance"]["position_error_rms_m"] = v
        (d / "metrics.json").write_text(json.dumps(doc))
    result, _, _ = compare_runs(tiny, huge)
    f = {f.field: f for f in result.pairs[0].fields}["position_error_rms_m"]
    assert f.difference == pytest.approx(1e300) and f.ratio is None
    assert "not a finite number" in f.ratio_null_reason
    json.dumps(result.to_dict(), allow_nan=False)


def test_a_long_folder_is_named_by_its_last_components():
    from hri_tools.replay.compare_runs import TITLE_CHARS, _shown

    long = "/" + "/".join(f"folder{k:02d}" for k in range(20)) + "/exp1_ellipsoids"
    got = _shown(long)
    assert len(got) <= TITLE_CHARS and got.startswith("…/") and long.endswith(got[1:])
    assert _shown("out/e1") == "out/e1"
    assert _shown("/" + "x" * 200) == "…/" + "x" * 200  # at least the last component
