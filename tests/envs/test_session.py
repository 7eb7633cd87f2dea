"""Go2Session: ticks at the control rate, frames at 2 Hz, recovery in place keeps the clock."""

from __future__ import annotations

import numpy as np

from envs.session import Go2Session, proprio_mapping
from envs.world.scenario import load_scenario


def test_ticks_frames_and_recovery():
    with Go2Session(load_scenario("quick")) as s:
        s.reset()
        s.set_command(0.4, 0.0, 0.0)
        frames = []
        while s.time_s < 2.0:
            tick = s.tick()
            assert not tick.fallen
            if tick.frame is not None:
                frames.append(tick.frame.stamp_s)
        assert np.allclose(frames, [0.0, 0.5, 1.0, 1.5, 2.0], atol=1.01 * s.control_dt_s)
        assert abs(s.control_dt_s - 0.004) < 1e-12
        m = proprio_mapping(s.state)
        assert m["foot_jacobians_base"].shape == (4, 3, 3) and m["stamp_s"] == s.time_s
        x_before, t_before = s.state.base_pos[0], s.time_s
        assert x_before > 1.3  # it walked forward
        state = s.recover()
        assert s.interventions == 1 and 0 <= state.stamp_s - t_before <= s.control_dt_s + 1e-9  # time goes on
        assert abs(state.base_pos[0] - x_before) < 1e-6 and abs(state.base_pos[2] - 0.30) < 0.05
        s.tick()
        assert s.time_s > t_before
