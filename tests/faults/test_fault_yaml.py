"""Safe YAML everywhere a YAML file is read: configurations, extrinsics, scenarios.

An alias bomb, 5000-deep nesting, non-UTF-8 bytes and a 6000-digit integer each
end as one line naming the file, exit 2, inputs untouched; the alias bomb also
under an address-space cap (bounded memory)."""

from __future__ import annotations

import pytest

from hri_tools import yaml_io
from tests.faults.conftest import digests, hri_bounded

#: A 463-byte "billion laughs": 9^9 strings once expanded (padded by a comment).
_LAUGHS = "".join([
    'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n',
    *(f"{c}: &{c} [{','.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi",
                                                                 strict=True)),
])
BOMB = _LAUGHS + "#" * (462 - len(_LAUGHS)) + "\n"

CASES = {
    "bomb": (BOMB.encode(), "alias"),
    "deep": (("[" * 5000 + "]" * 5000).encode(), "nested deeper"),
    "binary": (b"controller:\n  k_p: \xff\xfe\x00\n", "not UTF-8"),
    "bigint": (("controller:\n  k_p: " + "9" * 6000 + "\n").encode(), "cannot be read"),
    "invalid": (b"controller: [1, 2\n", "not valid YAML"),
}


def test_the_bomb_is_463_bytes():
    assert len(BOMB.encode()) == 463


@pytest.fixture(params=sorted(CASES))
def bad_yaml(request, tmp_path):
    data, message = CASES[request.param]
    p = tmp_path / f"{request.param}.yaml"
    p.write_bytes(data)
    return p, message


@pytest.mark.parametrize("command", [
    ("config", "check", "{f}"),
    ("config", "show", "{f}"),
    ("filter", "{log}", "--config", "{f}"),
    ("replay", "{log}", "--config", "{f}", "-o", "{tmp}/r"),
    ("record", "--scenario", "sim1", "--config", "{f}", "-o", "{tmp}/r.mcap"),
    ("record", "--scenario", "{f}", "-o", "{tmp}/r.mcap"),
    ("filter", "{log}", "--extrinsics", "{f}"),
])
def test_bad_yaml_is_one_line_exit_2(hri, tmp_path, log_copy, bad_yaml, command):
    f, message = bad_yaml
    before = digests([f, log_copy])
    r = hri(*[a.format(f=f, log=log_copy, tmp=tmp_path) for a in command])
    line = r.one_line(2, f.name, message)
    assert len(line) < 300
    assert digests([f, log_copy]) == before
    assert not any(p.name.startswith("r") for p in tmp_path.iterdir())


def test_alias_bomb_under_a_memory_cap(tmp_path):
    f = tmp_path / "bomb.yaml"
    f.write_text(BOMB)
    hri_bounded("config", "check", f).one_line(2, "bomb.yaml", "alias")


def test_deep_nesting_under_a_memory_cap(tmp_path):
    f = tmp_path / "deep.yaml"
    f.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    hri_bounded("config", "check", f).one_line(2, "deep.yaml", "nested deeper")


def test_loader_caps(tmp_path):
    p = tmp_path / "big.yaml"
    p.write_text("a: " + "x" * 2000 + "\n")
    with pytest.raises(yaml_io.YamlError, match="larger than the 1000 byte cap"):
        yaml_io.load(p, max_bytes=1000)
    assert yaml_io.loads("a: [[1]]", source="s") == {"a": [[1]]}
    with pytest.raises(yaml_io.YamlError, match="cap of 2 levels"):
        yaml_io.loads("a: [[1]]", source="s", max_depth=2)
    assert yaml_io.loads("a: &x 1\nb: 2\n", source="s") == {"a": 1, "b": 2}  # anchors alone


def test_values_quoted_in_errors_are_truncated(hri, tmp_path):
    f = tmp_path / "long.yaml"
    f.write_text("controller:\n  task: " + "x" * 3000 + "\n")
    line = hri("config", "check", f).one_line(2, "controller.task")
    assert len(line) < 300
    f.write_text("controller:\n  " + "k" * 1000 + ": 1\n")
    assert len(hri("config", "check", f).one_line(2, "unknown key")) < 400


def test_the_in_process_memory_bound_bites():
    from tests.faults.conftest import bounded_memory

    with bounded_memory(256 * 1024**2), pytest.raises(MemoryError):
        bytearray(1024**3)


@pytest.mark.parametrize(("name", "data", "message"), [
    ("obs.json", b"[" * 100000 + b"]" * 100000, "nested too deep"),
    ("obs.json", b'[{"u": ' + b"9" * 6000 + b"}]", "not valid JSON"),
    ("obs.csv", b"label,u\n\xff\xfe,1\n", "not UTF-8"),
    ("ext.json", b"[" * 100000 + b"]" * 100000, "not valid JSON"),
])
def test_observation_and_json_files(hri, tmp_path, log_copy, name, data, message):
    f = tmp_path / name
    f.write_bytes(data)
    args = ("calibrate", "--observations", f) if name.startswith("obs") else \
        ("filter", log_copy, "--extrinsics", f)
    hri(*args).one_line(2, name, message)
    assert f.read_bytes() == data
