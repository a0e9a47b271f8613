"""Atomic writes: nothing under the final name until the write succeeds, no
temporary left behind on failure, and the usual file mode (not mkstemp's 0600)."""

from __future__ import annotations

import os

import pytest

from lvhinf._files import atomic_write, atomic_write_text


def test_a_written_file_has_the_mode_of_the_umask(tmp_path):
    mask = os.umask(0o022)
    os.umask(mask)
    path = atomic_write_text(tmp_path / "a.txt", "x")
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~mask
    assert path.read_text() == "x"


def test_a_failed_write_leaves_nothing(tmp_path):
    def fail(tmp):
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "b.csv", fail)
    assert list(tmp_path.iterdir()) == []
