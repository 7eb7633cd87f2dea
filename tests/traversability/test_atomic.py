"""The atomic writer: files get the mode plain open() would give (umask), and leftovers are removable."""

from __future__ import annotations

import os
import stat

import pytest

from common.atomic import current_umask, remove_stale_temporaries, write_text_atomic


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_atomic_write_respects_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        assert current_umask() == umask
        path = write_text_atomic(tmp_path / "summary.json", "{}\n")
        plain = tmp_path / "plain.txt"
        plain.write_text("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == mode == stat.S_IMODE(plain.stat().st_mode)


def test_remove_stale_temporaries_names_only_the_file_s_leftovers(tmp_path):
    for name in (".map.npz.abc.tmp", "map.npz.candidate", ".map.npz.candidate.q.tmp", ".other.npz.abc.tmp"):
        (tmp_path / name).write_text("x")
    removed = remove_stale_temporaries(tmp_path / "map.npz", ("", ".candidate"))
    assert sorted(p.name for p in removed) == [".map.npz.abc.tmp", ".map.npz.candidate.q.tmp", "map.npz.candidate"]
    assert [p.name for p in tmp_path.iterdir()] == [".other.npz.abc.tmp"]
