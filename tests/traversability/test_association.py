"""Causal association: never a frame after touchdown, nothing for unseen cells, bounded history."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from traversability.perception.association import AssociationConfig, AssociationHistory


def _square_patches(x0, y0, n=4, size=0.2):
    """n x n square footprints tiling [x0, x0 + n size] x [y0, y0 + n size]; descriptor = patch id."""
    corners, feats = [], []
    for i in range(n):
        for j in range(n):
            a, b = x0 + i * size, y0 + j * size
            corners.append([[a, b], [a + size, b], [a + size, b + size], [a, b + size]])
            feats.append([i * n + j, 0.0])
    return np.array(corners), np.array(feats, np.float32)


def test_lookup_returns_covering_patch_of_latest_prior_frame():
    h = AssociationHistory()
    c, f = _square_patches(0.0, 0.0)
    h.add_frame(1.0, c, f)
    h.add_frame(2.0, c, f + 100)
    m = h.lookup(0.31, 0.51, t_touchdown_s=2.5)
    assert m is not None and m.frame_stamp_s == 2.0
    assert m.descriptor[0] == 100 + 1 * 4 + 2  # patch (i=1, j=2)
    m = h.lookup(0.31, 0.51, t_touchdown_s=1.5)
    assert m.frame_stamp_s == 1.0 and m.descriptor[0] == 6


def test_unseen_cell_gives_nothing_and_old_frames_expire():
    h = AssociationHistory()
    c, f = _square_patches(0.0, 0.0)
    h.add_frame(1.0, c, f)
    assert h.lookup(5.0, 5.0, 1.5) is None  # no frame saw this cell
    assert h.lookup(0.1, 0.1, 6.01) is None  # older than 5 s at touchdown
    assert h.lookup(0.1, 0.1, 5.99) is not None


def test_invalid_patches_cover_nothing():
    h = AssociationHistory()
    c, f = _square_patches(0.0, 0.0)
    valid = np.ones(len(c), bool)
    valid[0] = False  # patch (0, 0) had no depth
    h.add_frame(1.0, c, f, valid=valid)
    assert h.lookup(0.1, 0.1, 2.0) is None
    assert h.lookup(0.3, 0.1, 2.0).descriptor[0] == 4


@settings(max_examples=200, deadline=None)
@given(
    frames=st.lists(st.tuples(st.floats(0, 20), st.integers(0, 3)), min_size=1, max_size=25),
    t_td=st.floats(0, 20),
    where=st.tuples(st.floats(-0.5, 1.5), st.floats(-0.5, 1.5)),
)
def test_adversarial_timing_never_leaks_future_frames(frames, t_td, where):
    """Frames arrive in any order with any stamps; a lookup never returns one after touchdown,
    and returns the newest qualifying frame whenever one exists."""
    h = AssociationHistory(AssociationConfig(max_frames=64))
    c, f = _square_patches(0.0, 0.0, n=4, size=0.25)
    for k, (stamp, shift) in enumerate(frames):
        h.add_frame(stamp, c + shift * 0.25, f + 1000 * k)
    m = h.lookup(where[0], where[1], t_td)
    newest = max(s for s, _ in frames)
    kept = [(s, sh) for s, sh in frames if s >= newest - 7.0]
    eligible = [
        s
        for s, sh in kept
        if s <= t_td
        and t_td - s <= 5.0
        and sh * 0.25 <= where[0] < sh * 0.25 + 1.0
        and sh * 0.25 <= where[1] < sh * 0.25 + 1.0
    ]
    if m is not None:
        assert m.frame_stamp_s <= t_td
        assert t_td - m.frame_stamp_s <= 5.0
    interior = all(abs((w / 0.05) - round(w / 0.05)) > 1e-6 for w in where)
    if eligible and interior:
        assert m is not None and m.frame_stamp_s == pytest.approx(max(eligible))


def test_frame_arriving_after_touchdown_is_not_used():
    h = AssociationHistory()
    c, f = _square_patches(0.0, 0.0)
    h.add_frame(1.0, c, f)
    t_td = 1.4
    h.add_frame(1.5, c, f + 50)  # arrives (and is stamped) after the touchdown
    m = h.lookup(0.1, 0.1, t_td)
    assert m.frame_stamp_s == 1.0 and m.descriptor[0] == 0


def test_history_stays_bounded():
    cfg = AssociationConfig(max_age_s=5.0, max_lookup_delay_s=2.0, max_frames=32)
    h = AssociationHistory(cfg)
    c, f = _square_patches(0.0, 0.0)
    for k in range(1000):
        h.add_frame(k * 0.5, c, f)
        assert len(h) <= 15  # 7 s of frames at 2 Hz
    assert min(h.stamps_s) >= 999 * 0.5 - 7.0
    fast = AssociationHistory(cfg)
    for k in range(500):
        fast.add_frame(k * 0.01, c, f)  # 100 Hz: the frame cap binds
        assert len(fast) <= 32


def test_nearest_patch_owns_shared_cells():
    h = AssociationHistory()
    big = np.array([[[0, 0], [1.2, 0], [1.2, 1.2], [0, 1.2]], [[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]]], float)
    h.add_frame(0.0, big, np.array([[1.0], [2.0]], np.float32))
    assert h.lookup(0.52, 0.52, 0.1).descriptor[0] == 2.0  # small patch centred here wins
    assert h.lookup(0.1, 0.9, 0.1).descriptor[0] == 1.0


def test_lookup_views_are_newest_first_and_causal():
    h = AssociationHistory()
    c, f = _square_patches(0.0, 0.0)
    for k, stamp in enumerate((1.0, 2.0, 3.0, 4.0)):
        h.add_frame(stamp, c, f + 100 * k)
    views = h.lookup_views(0.1, 0.1, t_touchdown_s=3.5, max_views=5)
    assert [v.frame_stamp_s for v in views] == [3.0, 2.0, 1.0]
    assert [v.descriptor[0] for v in views] == [200, 100, 0]
    assert [v.frame_stamp_s for v in h.lookup_views(0.1, 0.1, 3.5, max_views=2)] == [3.0, 2.0]
    assert h.lookup(0.1, 0.1, 3.5).frame_stamp_s == 3.0
    with pytest.raises(ValueError, match="max_views"):
        h.lookup_views(0.1, 0.1, 3.5, max_views=0)
