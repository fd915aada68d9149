"""How ``compare_runs.load_metrics`` reads ``metrics.json``: at most the YAML files'
byte cap (``yaml_io.MAX_BYTES``), strict UTF-8, each failure one error naming the file;
through ``hri compare`` one line and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hri_tools import yaml_io
from hri_tools.replay.compare_runs import METRICS, CompareError, load_metrics


def _folder(tmp_path: Path, name: str, data: bytes) -> Path:
    d = tmp_path / name
    d.mkdir()
    (d / METRICS).write_bytes(data)
    return d


def _padded(n: int) -> bytes:
    """A JSON object of exactly ``n`` bytes (trailing spaces), not a metrics document."""
    text = json.dumps({"document": "other"}).encode()
    return text + b" " * (n - len(text))


def test_a_file_at_the_cap_is_read_one_byte_more_is_refused(tmp_path):
    cap = 4096
    at = _folder(tmp_path, "at", _padded(cap))
    with pytest.raises(CompareError, match="not 'metrics'"):  # read and parsed
        load_metrics(at, max_bytes=cap)
    over = _folder(tmp_path, "over", _padded(cap + 1))
    with pytest.raises(CompareError) as err:
        load_metrics(over, max_bytes=cap)
    assert err.value.path == str(over / METRICS)
    assert err.value.reason == f"larger than the {cap} byte cap"
    assert err.value.field is None


def test_the_default_cap_is_the_yaml_files_one():
    import inspect

    default = inspect.signature(load_metrics).parameters["max_bytes"].default
    assert default == yaml_io.MAX_BYTES == 16 * 1024 * 1024


def test_not_utf8_names_the_file_and_the_byte(tmp_path):
    data = b'{"document": "metrics", "x": "\xff"}'
    bad = _folder(tmp_path, "bad", data)
    with pytest.raises(CompareError) as err:
        load_metrics(bad)
    assert err.value.path == str(bad / METRICS)
    assert err.value.reason == f"not UTF-8 text (byte 0xff at offset {data.index(0xff)}) (line 1)"


def test_hri_compare_over_the_cap_is_one_line_exit_2(hri_cli, tmp_path):
    """A real file one byte over 16 MiB (sparse: its pages are zeros), as A and as B
    (A a metrics document that passes reading, so that B is read)."""
    big = tmp_path / "big"
    big.mkdir()
    with open(big / METRICS, "wb") as fh:
        fh.truncate(yaml_io.MAX_BYTES + 1)
    other = _folder(tmp_path, "other", json.dumps({"document": "metrics"}).encode())
    for args in ((big, other), (other, big)):
        code, out, err = hri_cli("compare", *args, "--json")
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert code == 2 and out == "" and len(lines) == 1 and "Traceback" not in err, err
        assert f"{big / METRICS}: larger than the {yaml_io.MAX_BYTES} byte cap" in lines[0]
