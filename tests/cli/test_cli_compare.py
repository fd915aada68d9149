"""``hri compare DIR_A DIR_B`` and the summary of ``hri replay A B -o DIR``: tables,
strict JSON, the written files, and bad input as one line with exit 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import jsonschema
import pytest

from hri_tools.replay.metrics_common import HEADLINE
from hri_tools.replay.metrics_schema import SCHEMA_PATH

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
SCHEMA = json.loads(SCHEMA_PATH.read_text())


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory) -> tuple[Path, Path]:
    """Two replays of one log: the default filter and ellipsoids (0.3 s each)."""
    from hri_tools.config import Config
    from hri_tools.replay.report import ReplayJob, run_job
    from hri_tools.replay.run import ReplayOptions

    base = tmp_path_factory.mktemp("runs")
    log = str(FIXTURES / "exp1_closed_loop.mcap")
    for name, method in (("a", None), ("b", "ellipsoids")):
        run_job(ReplayJob(log, str(base / name), Config(), ReplayOptions(method=method, end=0.3),
                          figures=False, mcap=False))
    return base / "a", base / "b"


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_compare_table(hri_cli, two_runs):
    a, b = two_runs
    code, out, err = hri_cli("compare", a, b)
    assert code == 0, err
    assert "B − A" in out and "Settings that differ" in out
    assert "options.method" in out and "ellipsoids" in out


def test_compare_json_and_outputs(hri_cli, two_runs, tmp_path):
    a, b = two_runs
    code, out, err = hri_cli("compare", a, b, "--json", "-o", tmp_path / "cmp")
    assert code == 0, err
    data = json.loads(out)
    (pair,) = data["pairs"]
    assert [f["field"] for f in pair["fields"]] == list(HEADLINE)
    assert {(s["key"], s["a"], s["b"]) for s in data["settings"]} >= {
        ("options.method", "spheres", "ellipsoids")}
    assert sorted(p.name for p in (tmp_path / "cmp").iterdir()) == ["compare.json",
                                                                     "differences.png"]
    assert json.loads((tmp_path / "cmp" / "compare.json").read_text())["pairs"] == data["pairs"]
    code, _, err = hri_cli("compare", a, b, "-o", tmp_path / "cmp")  # exists: --force
    assert code == 2 and "--force" in one_line(err)


def test_compare_bad_input_one_line_exit_2(hri_cli, two_runs, tmp_path):
    a, _ = two_runs
    code, _, err = hri_cli("compare", a, tmp_path)
    assert code == 2 and "no metrics.json" in one_line(err)
    bad = tmp_path / "bad"
    bad.mkdir()
    doc = json.loads((a / "metrics.json").read_text())
    del doc["runs"]["replay"]["duration_s"]
    (bad / "metrics.json").write_text(json.dumps(doc))
    code, _, err = hri_cli("compare", a, bad)
    assert code == 2 and "duration_s" in one_line(err)
    doc["schema_version"] = 7
    (bad / "metrics.json").write_text(json.dumps(doc))
    code, _, err = hri_cli("compare", a, bad)
    assert code == 2 and "schema version 7" in one_line(err)


@pytest.mark.parametrize("tok", ["NaN", "Infinity"])
def test_compare_a_nan_token_one_line_exit_2(hri_cli, two_runs, tmp_path, tok):
    """A literal NaN / Infinity token in a copied metrics.json: one line naming the
    field, exit 2, with -o (nothing written) and with --json (no "b": null)."""
    a, _ = two_runs
    bad = tmp_path / "bad"
    bad.mkdir()
    doc = json.loads((a / "metrics.json").read_text())
    doc["runs"]["replay"]["position_error_max_m"] = float(tok.replace("Infinity", "inf"))
    (bad / "metrics.json").write_text(json.dumps(doc, indent=2))
    assert f'"position_error_max_m": {tok},' in (bad / "metrics.json").read_text()
    for extra in (("-o", tmp_path / "cmp"), ("--json",)):
        code, out, err = hri_cli("compare", a, bad, *extra)
        line = one_line(err)
        assert code == 2 and "$.runs.replay.position_error_max_m" in line, line
        assert f"{tok} is not strict JSON" in line and out == ""
    assert not (tmp_path / "cmp").exists()


def test_compare_a_summary_one_line_exit_2(hri_cli, two_runs, tmp_path):
    a, _ = two_runs
    summary = tmp_path / "summary"
    summary.mkdir()
    doc = {"document": "summary", "schema_version": 1, "command": "replay", "columns": [],
           "rows": []}
    (summary / "metrics.json").write_text(json.dumps(doc))
    code, _, err = hri_cli("compare", summary, a, "--json")
    assert code == 2 and "document: summary" in one_line(err)


def test_replay_of_many_logs_writes_one_summary(hri_cli, tmp_path):
    logs = [FIXTURES / "exp1_closed_loop.mcap", FIXTURES / "exp3_closed_loop.mcap"]
    out = tmp_path / "many"
    code, stdout, err = hri_cli("replay", *logs, "--end", "0.3", "--compare", "-o", out,
                                "--no-figures", "--no-mcap")
    assert code == 0, err
    assert "Summary of 2 logs" in stdout and "Replay of" not in stdout  # one table
    doc = json.loads((out / "summary.json").read_text())
    jsonschema.Draft202012Validator(SCHEMA).validate(doc)
    assert [(r["log"], r["run"]) for r in doc["rows"]] == [
        (p.name, run) for p in logs for run in ("avoidance", "no_avoidance")]
    for row in doc["rows"]:  # each row is the run's own numbers in its metrics.json
        m = json.loads((out / row["out_dir"] / "metrics.json").read_text())["runs"][row["run"]]
        assert all(row[k] == m[k] for k in HEADLINE)
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [c["name"] for c in doc["columns"]] == list(rows[0])
    for r, j in zip(rows, doc["rows"], strict=True):
        for k in HEADLINE:
            v = j[k]
            want = "" if v is None else ("true" if v is True else "false" if v is False
                                         else repr(v) if isinstance(v, float) else str(v))
            assert r[k] == want, k
    code, stdout, err = hri_cli("replay", *logs, "--end", "0.3", "-o", out, "--json",
                                "--no-figures", "--no-mcap")
    assert code == 2 and "--force" in one_line(err)  # the folder and its summary exist
    code, stdout, err = hri_cli("replay", *logs, "--end", "0.3", "-o", out, "--json",
                                "--no-figures", "--no-mcap", "--force")
    assert code == 0, err
    assert json.loads(stdout)["summary"] == json.loads((out / "summary.json").read_text())
