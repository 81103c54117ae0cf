"""Atomic writes: all or nothing, through symlinks, with ordinary permissions."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from stlc.fileio import atomic_open, atomic_write_text


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_new_file_gets_umask_mode_and_existing_keeps_its_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "new.txt", "x")
        assert (tmp_path / "new.txt").stat().st_mode & 0o777 == 0o644
        kept = tmp_path / "kept.txt"
        kept.write_text("a")
        kept.chmod(0o640)
        atomic_write_text(kept, "b")
        assert kept.stat().st_mode & 0o777 == 0o640 and kept.read_text() == "b"
    finally:
        os.umask(old)


def test_symlink_is_followed(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("a")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic_write_text(link, "b")
    assert link.is_symlink() and real.read_text() == "b"


# ---- issue 13: only regular files are replaced ------------------------------------------------

import errno  # noqa: E402
import stat  # noqa: E402
import tempfile  # noqa: E402

from stlc.fileio import OutputError, check_output, missing_folders  # noqa: E402


def test_fifo_is_refused_and_stays_a_fifo(tmp_path: Path) -> None:
    """`-o f` onto a FIFO replaced it with a regular JSON file (exit 0)."""
    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    for attempt in (lambda: check_output(fifo), lambda: atomic_write_text(fifo, "x")):
        with pytest.raises(OutputError, match="it is a FIFO"):
            attempt()
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_device_node_and_folder_are_refused(tmp_path: Path) -> None:
    # A node of its own (the code before the fix replaced the device: not the real /dev/null, then).
    device = tmp_path / "null"
    try:
        os.mknod(device, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except (PermissionError, AttributeError):
        pytest.skip("making a device node needs root")
    for attempt in (lambda: check_output(device), lambda: atomic_write_text(device, "x")):
        with pytest.raises(OutputError, match="a character device"):
            attempt()
    with pytest.raises(OutputError, match="it is a folder"):
        atomic_write_text(tmp_path, "x")
    assert stat.S_ISCHR(os.stat(device).st_mode)
    if stat.S_ISCHR(os.stat("/dev/null").st_mode):
        with pytest.raises(OutputError, match="use - for standard output"):
            check_output("/dev/null")


def test_read_only_file_is_refused_even_for_root(tmp_path: Path) -> None:
    """`fmt --write` on a mode-0444 file rewrote it and exited 0 (root may write anything)."""
    ro = tmp_path / "ro.txt"
    ro.write_text("old")
    ro.chmod(0o444)
    with pytest.raises(OutputError, match="read-only") as info:
        atomic_write_text(ro, "new")
    assert info.value.filename == str(ro) and info.value.errno == errno.EACCES
    assert ro.read_text() == "old"


def test_folder_where_no_file_can_be_created_names_the_users_file(tmp_path: Path, monkeypatch) -> None:
    """In a read-only folder the error named the temporary file (.x.stl.abc123.tmp), not the spec."""
    def refuse(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp_path / ".x.stl.abc123.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError) as info:
        atomic_write_text(tmp_path / "x.stl", "x")
    assert info.value.filename == str(tmp_path / "x.stl") and ".tmp" not in str(info.value)
    assert "Permission denied" in info.value.strerror


def test_missing_folders_are_named_before_the_write_creates_them(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b" / "x.json"
    assert check_output(target) == (tmp_path / "a", tmp_path / "a" / "b")
    assert not (tmp_path / "a").exists()  # the check creates nothing
    atomic_write_text(target, "x")
    assert target.read_text() == "x" and missing_folders(target) == ()


def test_dash_is_standard_output_written_in_one_piece(capsys) -> None:
    with pytest.raises(RuntimeError):
        with atomic_open("-") as fh:
            fh.write("half")
            raise RuntimeError("boom")
    assert capsys.readouterr().out == ""
    atomic_write_text("-", "whole\n")
    assert capsys.readouterr().out == "whole\n"
    assert check_output("-") == ()


def test_stdout_into_a_pipe_nobody_reads_is_refused_before_the_work(monkeypatch) -> None:
    """`-o /dev/stdout` into a closed pipe failed only after the solve."""
    import io
    import sys

    r, w = os.pipe()
    os.close(r)
    try:
        monkeypatch.setattr(sys, "stdout", io.TextIOWrapper(io.FileIO(w, "w", closefd=False)))
        with pytest.raises(OutputError, match="standard output"):
            check_output("-")
    finally:
        os.close(w)
