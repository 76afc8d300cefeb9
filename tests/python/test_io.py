"""flexarm.io: whole files and folders or nothing, whatever the output path is."""

from __future__ import annotations

import errno
import math
import os
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from flexarm import io
from flexarm.io import OutputError, atomic_write, atomic_write_bytes, replaced_folder


def dead_pid() -> int:
    """The PID of a process that has exited (and been reaped)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def entries(folder: Path) -> list[str]:
    return sorted(os.listdir(folder))


def test_to_jsonable_maps_numpy_complex_and_non_finite_values():
    value = {
        1: np.array([1.0, math.nan]),
        "c": 1 + 2j,
        "t": (np.int64(3), np.bool_(True), -math.inf),
    }
    assert io.to_jsonable(value) == {"1": [1.0, None], "c": [1.0, 2.0], "t": [3, True, "-inf"]}


def test_new_file_gets_the_usual_mode(tmp_path):
    umask = os.umask(0o027)
    try:
        atomic_write(tmp_path / "new.txt", lambda s: s.write("é\n"))
    finally:
        os.umask(umask)
    assert (tmp_path / "new.txt").read_bytes() == "é\n".encode()
    assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o640
    assert entries(tmp_path) == ["new.txt"]


@pytest.mark.parametrize("mode", [0o600, 0o755, 0o444])
def test_an_existing_file_keeps_its_mode(tmp_path, mode):
    path = tmp_path / "f.csv"
    path.write_text("old")
    path.chmod(mode)
    atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"new"
    assert stat.S_IMODE(path.stat().st_mode) == mode
    assert entries(tmp_path) == ["f.csv"]


def test_a_symlink_is_followed_and_kept(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "data.csv"
    target.write_text("old")
    target.chmod(0o600)
    link = tmp_path / "link.csv"
    link.symlink_to(Path("real") / "data.csv")
    atomic_write(link, lambda s: s.write("new"))
    assert link.is_symlink() and os.readlink(link) == str(Path("real") / "data.csv")
    assert target.read_text() == "new" and stat.S_IMODE(target.stat().st_mode) == 0o600
    assert entries(tmp_path / "real") == ["data.csv"]


def test_a_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.csv"
    link.symlink_to("made.csv")
    atomic_write(link, lambda s: s.write("x"))
    assert link.is_symlink() and (tmp_path / "made.csv").read_text() == "x"


def test_a_character_device_is_written_in_place():
    atomic_write("/dev/null", lambda s: s.write("discarded"))
    before = os.stat("/dev/full")
    with pytest.raises(OutputError, match=r"cannot write /dev/full: No space left on device"):
        atomic_write_bytes("/dev/full", b"x" * 100_000)
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert after.st_mode == before.st_mode


def test_a_fifo_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    atomic_write(fifo, lambda s: s.write("through the pipe\n"))
    reader.join(timeout=30)
    assert received == [b"through the pipe\n"]
    assert stat.S_ISFIFO(fifo.lstat().st_mode) and entries(tmp_path) == ["pipe"]


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("", "must name a file or folder, got ''"),
        ("folder", "it is a folder"),
        ("missing/x.csv", "folder .*missing does not exist"),
        ("file/x.csv", "Not a directory"),
    ],
)
def test_paths_that_cannot_be_written(tmp_path, name, message):
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("keep")
    path = str(tmp_path / name) if name else ""
    with pytest.raises(OutputError, match=message):
        io.check_output_file(path)
    with pytest.raises(OutputError, match=message):
        atomic_write(path, lambda s: s.write("x"))
    assert entries(tmp_path) == ["file", "folder"] and entries(tmp_path / "folder") == []
    assert (tmp_path / "file").read_text() == "keep"


def test_a_failing_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "keep.csv"
    path.write_text("precious")

    def fail(stream):
        stream.write("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, fail)
    assert path.read_text() == "precious" and entries(tmp_path) == ["keep.csv"]


def test_leftovers_of_dead_runs_are_removed_and_those_of_live_runs_kept(tmp_path):
    dead, alive = dead_pid(), os.getppid()
    (tmp_path / f".out.csv.flexarm-tmp.{dead}").write_text("killed run")
    (tmp_path / f".out.csv.flexarm-tmp.{alive}").write_text("running")
    (tmp_path / f".other.csv.flexarm-tmp.{dead}").write_text("another file's")
    (tmp_path / f".out.csv.flexarm-tmp.{dead}.old").mkdir()
    atomic_write(tmp_path / "out.csv", lambda s: s.write("x"))
    assert entries(tmp_path) == [
        f".other.csv.flexarm-tmp.{dead}",
        f".out.csv.flexarm-tmp.{alive}",
        "out.csv",
    ]


def _fill(folder: Path, tag: str) -> None:
    (folder / "sub").mkdir()
    (folder / "index.html").write_text(tag)
    (folder / "sub" / "data.csv").write_text(tag)


ALLOWED = frozenset({"index.html", "sub"})


def test_replaced_folder_creates_and_replaces_whole(tmp_path):
    out = tmp_path / "a" / "b" / "report"
    with replaced_folder(out, ALLOWED) as tmp:
        assert tmp.parent == out.parent and not out.exists()
        _fill(tmp, "one")
    with replaced_folder(out, ALLOWED) as tmp:
        (tmp / "index.html").write_text("two")
    assert entries(out) == ["index.html"] and (out / "index.html").read_text() == "two"
    assert entries(out.parent) == ["report"]


@pytest.mark.parametrize("exchange", [True, False], ids=["exchange", "locked-rename"])
def test_a_failure_keeps_the_old_folder_and_leaves_nothing(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(io, "_renameat2", None)
    out = tmp_path / "report"
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "old")
    out.chmod(0o750)
    for error in (KeyboardInterrupt, ValueError):
        with pytest.raises(error), replaced_folder(out, ALLOWED) as tmp:
            _fill(tmp, "new")
            raise error
    assert (out / "index.html").read_text() == "old" and entries(tmp_path) == ["report"]
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "new")
    assert (out / "sub" / "data.csv").read_text() == "new" and entries(tmp_path) == ["report"]
    assert stat.S_IMODE(out.stat().st_mode) == 0o750
    # a new folder in new parent folders: nothing at all is left
    deep = tmp_path / "x" / "y" / "report"
    with pytest.raises(ValueError), replaced_folder(deep, ALLOWED):
        raise ValueError
    assert entries(tmp_path) == ["report"]


def test_replaced_folder_follows_a_symlink(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to("real")
    with replaced_folder(tmp_path / "link", ALLOWED) as tmp:
        _fill(tmp, "via link")
    assert (tmp_path / "link").is_symlink()
    assert (tmp_path / "real" / "index.html").read_text() == "via link"


def test_replaced_folder_refuses_what_it_must_not_replace(tmp_path):
    (tmp_path / "file").write_text("keep")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    for path, message in (
        ("", "must name a file or folder"),
        (tmp_path / "file", "it is not a folder"),
        (tmp_path / "mine", "holds 'notes.txt'"),
        ("/", "root folder"),
    ):
        with pytest.raises(OutputError, match=message), replaced_folder(path, ALLOWED):
            pytest.fail("the body must not run")
    assert entries(tmp_path) == ["file", "mine"] and entries(tmp_path / "mine") == ["notes.txt"]


_WRITER = """
import sys, time
from pathlib import Path
from flexarm import io
if sys.argv[3] == "locked-rename":
    io._renameat2 = None
tag, rounds = sys.argv[2], 15
for i in range(rounds):
    with io.replaced_folder(sys.argv[1], frozenset({"a", "b", "sub"})) as tmp:
        (tmp / "sub").mkdir()
        for name in ("a", "b", "sub/c"):
            (tmp / name).write_text(f"{tag}-{i}")
            time.sleep(0.001)
"""

_READER = """
import os, sys, time
out, mixed, seen = sys.argv[1], [], set()
deadline = time.monotonic() + 60
while time.monotonic() < deadline and not os.path.exists(sys.argv[2]):
    try:
        fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)  # one snapshot of the folder
    except FileNotFoundError:
        continue
    texts = set()
    try:
        sub = os.open("sub", os.O_RDONLY | os.O_DIRECTORY, dir_fd=fd)
        try:
            for name, folder in (("a", fd), ("b", fd), ("c", sub)):
                with open(os.open(name, os.O_RDONLY, dir_fd=folder)) as f:
                    texts.add(f.read())
        finally:
            os.close(sub)
    except FileNotFoundError:
        pass  # an old version being removed after a swap: gone, but never mixed
    finally:
        os.close(fd)
    seen |= texts
    if len(texts) > 1:
        mixed.append(sorted(texts))
print(len(seen), mixed[:3])
"""


@pytest.mark.parametrize("how", ["exchange", "locked-rename"])
def test_concurrent_writers_and_a_reader_never_see_a_mix(tmp_path, how):
    """Three processes replace the folder 15 times each while a fourth reads it through one
    folder descriptor at a time: every snapshot is one whole version."""
    out, done = tmp_path / "out", tmp_path / "done"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    reader = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(_READER), str(out), str(done)],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    writers = [
        subprocess.Popen([sys.executable, "-c", _WRITER, str(out), f"w{k}", how], env=env)
        for k in range(3)
    ]
    assert [w.wait(timeout=120) for w in writers] == [0, 0, 0]
    done.touch()
    seen, mixed = reader.communicate(timeout=120)[0].split(" ", 1)
    assert mixed.strip() == "[]"
    assert int(seen) > 1  # the reader did see several versions
    final = {(out / n).read_text() for n in ("a", "b", "sub/c")}
    assert len(final) == 1 and final.pop().endswith("-14")
    assert entries(tmp_path) == ["done", "out"]


def test_a_finished_locked_swap_leaves_another_runs_swap_alone(tmp_path, monkeypatch):
    """The cause of the once-flaky [locked-rename] case above: a run whose swap has finished
    found the folder missing (another run between its two renames) and put its own old
    folder back there, so the other run's second rename failed. Only a run interrupted in
    its own swap puts an old folder back, under the lock."""
    monkeypatch.setattr(io, "_renameat2", None)
    out = tmp_path / "report"
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "old")
    real_swap = io._swap_into_place

    def swap_then_another_run_begins_its_own(new, target):
        real_swap(new, target)
        os.rename(target, tmp_path / "other.old")  # the other run's first rename

    monkeypatch.setattr(io, "_swap_into_place", swap_then_another_run_begins_its_own)
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "new")
    assert not os.path.lexists(out)  # free for the other run's second rename
    assert (tmp_path / "other.old" / "index.html").read_text() == "new"
    assert entries(tmp_path) == ["other.old"]


def test_a_folder_swapped_aside_while_it_is_checked_is_written_as_new(tmp_path, monkeypatch):
    """The other cause of the once-flaky [locked-rename] case: another run's locked swap
    moved the folder aside between the check that it exists and the look inside it, which
    was an error ("No such file or directory")."""
    monkeypatch.setattr(io, "_renameat2", None)
    out = tmp_path / "report"
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "old")
    real_listdir, missed = os.listdir, []

    def listdir(path):
        if Path(path).name == "report" and not missed:
            missed.append(path)
            raise FileNotFoundError(errno.ENOENT, "No such file or directory", str(path))
        return real_listdir(path)

    monkeypatch.setattr(io.os, "listdir", listdir)
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "new")
    assert missed and (out / "index.html").read_text() == "new"


def test_an_interrupt_inside_the_locked_swap_puts_the_old_folder_back(tmp_path, monkeypatch):
    monkeypatch.setattr(io, "_renameat2", None)
    out = tmp_path / "report"
    with replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "old")
    real_rename = os.rename

    def rename(src, dst):
        real_rename(src, dst)
        if str(dst).endswith(".old"):  # between moving the old folder aside and the new in
            raise KeyboardInterrupt

    monkeypatch.setattr(io.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt), replaced_folder(out, ALLOWED) as tmp:
        _fill(tmp, "new")
    monkeypatch.setattr(io.os, "rename", real_rename)
    assert (out / "index.html").read_text() == "old" and entries(tmp_path) == ["report"]
