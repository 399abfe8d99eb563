"""Temporary-file-and-rename writing (pointparts.io._atomic)."""

from __future__ import annotations

import os

import pytest

from pointparts.errors import InvalidInputError
from pointparts.io._atomic import atomic_output, check_output_path


def test_writes_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "a.bin"
    with atomic_output(out) as fh:
        fh.write(b"data")
    assert out.read_bytes() == b"data"
    assert os.listdir(tmp_path) == ["a.bin"]


def test_failure_leaves_nothing(tmp_path):
    out = tmp_path / "a.bin"
    with pytest.raises(RuntimeError), atomic_output(out) as fh:
        fh.write(b"half")
        raise RuntimeError("writer failed")
    assert os.listdir(tmp_path) == []


def test_existing_file_is_kept_without_overwrite(tmp_path):
    out = tmp_path / "a.bin"
    out.write_bytes(b"old")
    msg = r"a\.bin: output file exists \(pass overwrite=True or --overwrite"
    with pytest.raises(InvalidInputError, match=msg):
        with atomic_output(out) as fh:
            fh.write(b"new")
    assert out.read_bytes() == b"old"
    with atomic_output(out, overwrite=True) as fh:
        fh.write(b"new")
    assert out.read_bytes() == b"new"
    assert sorted(os.listdir(tmp_path)) == ["a.bin"]


def test_file_appearing_meanwhile_is_not_clobbered(tmp_path):
    out = tmp_path / "a.bin"
    with pytest.raises(InvalidInputError, match="output file exists"):
        with atomic_output(out) as fh:
            out.write_bytes(b"someone else")
            fh.write(b"mine")
    assert out.read_bytes() == b"someone else"
    assert os.listdir(tmp_path) == ["a.bin"]


def test_permissions_follow_umask(tmp_path):
    out = tmp_path / "a.bin"
    with atomic_output(out) as fh:
        fh.write(b"x")
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask


def test_bad_targets(tmp_path):
    with pytest.raises(InvalidInputError, match="is a directory"):
        check_output_path(tmp_path)
    with pytest.raises(InvalidInputError, match=r"output folder .*nope does not exist"):
        check_output_path(tmp_path / "nope" / "a.ply")
