"""The pipeline live in the simulator: frames fill the map and the association history,
contacts become causal samples whose view precedes touchdown."""

from __future__ import annotations

import numpy as np

from envs.session import Go2Session
from envs.world.scenario import load_scenario
from scripts.rollout import drive
from tests.helpers import tiny_model
from traversability.perception.backbones import make_backbone
from traversability.pipeline import PipelineConfig, TraversabilityPipeline


def _run(views: int, model=None, seconds: float = 6.0, max_range=None):
    scn = load_scenario("quick")
    session = Go2Session(scn)
    try:
        cfg = PipelineConfig(association_views=views, map_max_range_m=max_range)
        pipe = TraversabilityPipeline(make_backbone("texture"), model, cfg, robot_mass_kg=session.robot.total_mass)
        got = []
        session.reset()
        stats = drive(session, pipe, lambda t, x, y, yaw: (0.4, 0.0, 0.0), seconds, on_samples=got.extend)
    finally:
        session.close()
    return pipe, got, stats


def test_pipeline_produces_causal_samples_and_a_map():
    pipe, samples, stats = _run(views=1, model=tiny_model())
    assert stats.falls == 0 and stats.frames == pipe.stats.frames >= 12  # 2 Hz for 6 s
    assert len(samples) >= 20
    for s in samples:
        assert s.frame_stamp_s <= s.touchdown_s <= s.outcome.liftoff_s  # Eq. paper_causal_sample
        assert s.touchdown_s - s.frame_stamp_s <= 5.0
        assert s.descriptor.shape == (384,) and np.isfinite(s.descriptor).all()
        assert not s.outcome.rejected
    assert pipe.stats.samples == len(samples)
    assert pipe.stats.contacts == len(pipe.outcomes) >= len(samples)
    tau = pipe.map.tau()
    assert np.isfinite(tau).sum() > 500 and np.isnan(tau).sum() > 0  # seen and unknown cells
    assert np.nanmin(tau) >= 0.0 and np.nanmax(tau) <= 1.0


def test_more_views_pair_each_contact_with_earlier_frames_and_range_limits_the_map():
    pipe1, one, _ = _run(views=1, seconds=4.0)
    pipe3, three, _ = _run(views=3, model=tiny_model(), seconds=4.0, max_range=1.5)
    assert pipe1.stats.contacts == pipe3.stats.contacts  # same walk, same contacts
    assert len(one) < len(three) <= 3 * len(one)
    by_td = {}
    for s in three:
        by_td.setdefault((s.foot, s.touchdown_s), []).append(s.frame_stamp_s)
    assert all(stamps == sorted(stamps, reverse=True) and len(set(stamps)) == len(stamps) for stamps in by_td.values())
    newest = {(s.foot, s.touchdown_s): s.frame_stamp_s for s in one}
    assert all(max(v) == newest[k] for k, v in by_td.items() if k in newest)
    # with the map limited to 1.5 m, nothing farther than that from the path was written
    tau = pipe3.map.tau()
    assert np.isfinite(tau).sum() > 0
    ix, iy = np.nonzero(np.isfinite(tau))
    xy = pipe3.map.origin_xy + (np.column_stack([ix, iy]) + 0.5) * pipe3.map.resolution_m
    assert xy[:, 0].max() < 1.0 + 0.4 * 4.0 + 0.3 + 1.5 + 0.5
