"""The output guard: an output is never an input, never silently overwritten, never
created under a file or in /proc; a folder appears complete or not at all."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hri_tools import atomic
from tests.faults.conftest import digests, listing


@pytest.mark.parametrize("args", [
    ("info", "{log}", "--plot", "{log}"),
    ("filter", "{log}", "-o", "{log}"),
    ("convert", "{log}", "{log}"),
    ("calibrate", "{log}", "--save-observations", "{log}"),
    ("calibrate", "{log}", "--plot", "{log}"),
    ("calibrate", "{log}", "-o", "{log}"),
    ("doctor", "{log}", "--recover", "{log}"),
    ("info", "{log}", "--plot", "{link}"),
    ("filter", "{log}", "-o", "{hard}", "--force"),
])
def test_output_that_is_an_input_is_refused(hri, tmp_path, log_copy, args):
    link = tmp_path / "link.mcap"
    link.symlink_to(log_copy)
    hard = tmp_path / "hard.mcap"
    os.link(log_copy, hard)
    before = digests([log_copy])
    argv = [a.format(log=log_copy, link=link, hard=hard) for a in args]
    r = hri(*argv)
    r.one_line(2, "is the input", str(log_copy.name))
    assert digests([log_copy]) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.mcap", "in.mcap", "link.mcap"]


def test_replay_into_the_folder_holding_its_input_is_refused(hri, tmp_path, log_copy):
    d = tmp_path / "D"
    d.mkdir()
    log = d / "replay.mcap"
    log.write_bytes(log_copy.read_bytes())
    before = digests([log])
    hri("replay", log, "-o", d, "--force").one_line(2, "holds the input", "replay.mcap")
    assert digests([log]) == before and listing(d) == ["replay.mcap"]


@pytest.mark.parametrize("args", [
    ("info", "{log}", "--plot", "{out}"),
    ("filter", "{log}", "-o", "{out}"),
    ("convert", "{log}", "{out}"),
    ("doctor", "{log}", "--recover", "{out}"),
    ("record", "--scenario", "sim1", "-o", "{out}"),
    ("calibrate", "{log}", "-o", "{out}"),
    ("replay", "{log}", "-o", "{dir}"),
    ("simulate", "--scenario", "sim1", "-o", "{dir}"),
    ("control", "fields", "-o", "{dir}"),
])
def test_existing_output_needs_force(hri, tmp_path, log_copy, args):
    out = tmp_path / "old.bin"
    out.write_bytes(b"an earlier result")
    folder = tmp_path / "old"
    folder.mkdir()
    (folder / "metrics.json").write_text("{}")
    before = digests([out, folder / "metrics.json", log_copy])
    r = hri(*[a.format(log=log_copy, out=out, dir=folder) for a in args])
    r.one_line(2, "exists; pass --force")
    assert digests([out, folder / "metrics.json", log_copy]) == before
    assert listing(folder) == ["metrics.json"]


@pytest.mark.parametrize("where", ["{file}/x.png", "{file}/sub/x.png", "/proc/hri-x.png",
                                   "/proc/self/hri.png", "/dev/null", "/dev/hri-x.png"])
def test_output_under_a_file_or_in_proc_is_one_line(hri, log_copy, where):
    target = where.format(file=log_copy)
    hri("info", log_copy, "--plot", target, "--force").one_line(2, target)
    assert Path("/dev/null").is_char_device()


def test_output_folder_under_a_file(hri, log_copy):
    hri("control", "fields", "-o", f"{log_copy}/figs").one_line(2, "is a file")


# -- the library guard ---------------------------------------------------------------

def test_policy_refuses_inputs_and_existing_targets(tmp_path):
    src = tmp_path / "in.txt"
    src.write_text("input")
    old = tmp_path / "old.txt"
    old.write_text("old")
    with atomic.output_policy(force=False, inputs=[src]):
        with pytest.raises(atomic.OutputError, match="is the input"):
            atomic.write_text(src, "x")
        with pytest.raises(atomic.OutputError, match="exists; pass --force"):
            atomic.write_text(old, "x")
        atomic.write_text(tmp_path / "new.txt", "new")
    with atomic.output_policy(force=True, inputs=[src]):
        atomic.write_text(old, "replaced")
        with pytest.raises(atomic.OutputError, match="is the input"):
            atomic.write_text(src, "x")
    assert (src.read_text(), old.read_text()) == ("input", "replaced")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.txt", "new.txt", "old.txt"]


def test_target_appearing_while_writing_is_not_overwritten(tmp_path):
    target = tmp_path / "t.txt"
    with atomic.output_policy(force=False), \
            pytest.raises(atomic.OutputError, match="appeared"), \
            atomic.atomic_path(target) as tmp:
        tmp.write_text("mine")
        target.write_text("someone else's")
    assert target.read_text() == "someone else's"
    assert listing(tmp_path) == ["t.txt"]


def test_staged_folder_appears_complete_or_not_at_all(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(RuntimeError), atomic.staged_folders([target]) as st:
        (st[target] / "metrics.json").write_text("{}")
        raise RuntimeError("a failure half-way")
    assert listing(tmp_path) == []
    with atomic.staged_folders([target]) as st:
        (st[target] / "metrics.json").write_text("{}")
        assert not target.exists()  # nothing under the final name until the end
    assert listing(tmp_path) == ["out", "out/metrics.json"]
    assert (target.stat().st_mode & 0o777) == (0o777 & ~_umask())


def test_force_replaces_an_old_folder_only_at_the_end(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    (target / "old.json").write_text("old run")
    with pytest.raises(RuntimeError), atomic.staged_folders([target], force=True) as st:
        (st[target] / "new.json").write_text("new run")
        raise RuntimeError("killed between two files")
    assert listing(tmp_path) == ["out", "out/old.json"]  # the old run, whole
    with atomic.staged_folders([target], force=True) as st:
        (st[target] / "new.json").write_text("new run")
        assert (target / "old.json").exists()
    assert listing(tmp_path) == ["out", "out/new.json"]


def test_interrupted_folder_is_kept_as_partial(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(atomic.OutputInterrupted) as info, \
            atomic.staged_folders([target]) as st:
        (st[target] / "metrics.json").write_text("{}")
        raise KeyboardInterrupt
    assert not target.exists()
    assert listing(tmp_path) == ["out.partial", "out.partial/metrics.json"]
    assert "out.partial" in str(info.value)


def test_interrupted_file_goes_to_partial_with_the_recover_command(tmp_path):
    target = tmp_path / "log.mcap"
    with pytest.raises(atomic.OutputInterrupted) as info, atomic.interrupted_output([target]):
        target.write_bytes(b"finished by the writer, renamed onto the final name")
        raise KeyboardInterrupt
    assert not target.exists() and (tmp_path / "log.mcap.partial").exists()
    msg = str(info.value)
    assert f"hri doctor {tmp_path / 'log.mcap.partial'} --recover" in msg
    assert "\n" not in msg


def test_interrupt_leaves_an_older_file_alone(tmp_path):
    target = tmp_path / "log.mcap"
    target.write_bytes(b"an earlier log")
    with pytest.raises(atomic.OutputInterrupted) as info, atomic.interrupted_output([target]):
        raise KeyboardInterrupt
    assert target.read_bytes() == b"an earlier log"
    assert info.value.partials == [] and "no partial output kept" in str(info.value)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def test_record_keeps_an_unfinished_recording(hri, tmp_path):
    partial = tmp_path / "r.mcap.partial"
    partial.write_bytes(b"an unfinished recording someone may recover")
    before = digests([partial])
    hri("record", "--scenario", "sim1", "-o", tmp_path / "r.mcap", "--duration", "0.1",
        "--force").one_line(2, "r.mcap.partial", "--recover")
    assert digests([partial]) == before and not (tmp_path / "r.mcap").exists()


def test_file_output_that_is_a_folder(hri, tmp_path, log_copy):
    (tmp_path / "x.png").mkdir()
    hri("info", log_copy, "--plot", tmp_path / "x.png", "--force").one_line(2, "x.png",
                                                                     "--plot")


def _wrapped(inner: BaseException) -> SystemError:
    """What CPython hands on when a signal handler raises inside a C extension's call
    back into Python (seen from numba's dispatcher during ``hri record``)."""
    try:
        raise inner
    except BaseException as exc:
        try:
            raise SystemError("CPUDispatcher(...) returned a result with an exception set") \
                from exc
        except SystemError as wrapped:
            return wrapped


def test_an_interrupt_wrapped_by_a_c_extension_is_an_interrupt(tmp_path):
    """A SIGTERM whose KeyboardInterrupt comes back inside a SystemError (or an
    ImportError) keeps the partial file and folder as a bare one would; any other
    SystemError stays an error and keeps nothing."""
    target = tmp_path / "log.mcap"
    with pytest.raises(atomic.OutputInterrupted) as info, atomic.interrupted_output([target]):
        target.write_bytes(b"finished by the writer")
        raise _wrapped(KeyboardInterrupt("signal 15"))
    assert (tmp_path / "log.mcap.partial").exists() and not target.exists()
    assert "log.mcap.partial" in str(info.value)
    folder = tmp_path / "out"
    with pytest.raises(atomic.OutputInterrupted), atomic.staged_folders([folder]) as st:
        (st[folder] / "metrics.json").write_text("{}")
        raise _wrapped(KeyboardInterrupt("signal 15"))
    assert (tmp_path / "out.partial" / "metrics.json").exists() and not folder.exists()
    other = tmp_path / "other.mcap"
    with pytest.raises(SystemError), atomic.interrupted_output([other]):
        other.write_bytes(b"half")
        raise _wrapped(ValueError("a real bug"))
    assert other.exists() and not (tmp_path / "other.mcap.partial").exists()
    with pytest.raises(SystemError), atomic.staged_folders([tmp_path / "o2"]) as st:
        (st[tmp_path / "o2"] / "a.json").write_text("{}")
        raise _wrapped(ValueError("a real bug"))
    assert not (tmp_path / "o2").exists() and not (tmp_path / "o2.partial").exists()
    assert atomic.wrapped_interrupt(_wrapped(KeyboardInterrupt())) is not None
    assert atomic.wrapped_interrupt(ValueError()) is None


def test_the_cli_says_interrupted_for_a_wrapped_interrupt(tmp_path, capsys):
    """A command without outputs (no output guard) whose interrupt comes back wrapped in
    a SystemError: one line, exit 130 (the guard's own case is the test above)."""
    import click

    from cli.common import run

    @click.command()
    def cmd() -> None:
        raise _wrapped(KeyboardInterrupt("signal 15"))

    code = run(cmd, [])
    err = capsys.readouterr().err
    assert code == 130 and "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("hri: interrupted"), err
