"""Wrappers that put the traversability map into an agent's observation.

:class:`TraversabilityObservation` feeds the camera frames of a
:class:`envs.gym.go2_env.Go2TerrainEnv` through a
:class:`traversability.pipeline.TraversabilityPipeline` and adds ``trav_map``, an
egocentric crop of the pipeline's robot-centred map, to the observation.
:func:`make_map_env` builds the whole stack and is the entry point of ``Go2TerrainMap-v0``.

This is the one module of ``envs`` that imports ``traversability`` (DESIGN.md).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.gym.go2_env import Go2TerrainEnv
from traversability.contacts.indicators import INDICATORS
from traversability.mapping.gridmap import TraversabilityGridMap, as_weights
from traversability.perception.association import AssociationHistory
from traversability.pipeline import TraversabilityPipeline

#: channels of ``trav_map``, in order
MAP_CHANNELS: tuple[str, ...] = ("tau", "epistemic_std", "known")
#: upper bound of each channel (tau and the known mask lie in [0, 1]; the std is unbounded)
MAP_CHANNEL_HIGH = np.array([1.0, np.inf, 1.0], dtype=np.float32)


class TraversabilityObservation(gym.ObservationWrapper):
    """Add ``trav_map`` to a Dict observation: an egocentric crop of the traversability map.

    ``trav_map`` is a ``Box((3, size, size), float32)`` at ``resolution_m`` per cell, low 0,
    high 1 on channels 0 and 2 and inf on channel 1,
    (64 x 64 at 0.1 m by default, 6.4 m x 6.4 m around the robot). Axis 1 runs along the
    robot's heading (x forward: index ``size - 1`` is ahead), axis 2 along its left
    (y: index ``size - 1`` is to the left); the robot sits at the centre. Channels:

    | Channel | Content                                                                   |
    |---------|---------------------------------------------------------------------------|
    | 0       | tau in [0, 1] (fused traversability; 0 where unknown)                     |
    | 1       | epistemic std of the scores, sqrt of the fusion-weighted mean variance    |
    |         | (score units; 0 where unknown)                                            |
    | 2       | known mask: 1 where the map has observed the cell, else 0                 |

    Each cell samples the map's cell nearest to its centre; cells outside the map are
    unknown. Every frame the inner env captured during a step (``env.unwrapped.last_frames``)
    goes to ``pipeline.on_frame`` with the robot's position; on reset the pipeline's map,
    association history and contact tracker start empty, so episodes are independent.

    ## Version history
    * v0 (``Go2TerrainMap-v0``): initial version; finite bounds on the tau and known channels;
      an env built by :func:`make_map_env` pickles by its arguments (a fresh pipeline and map
      on unpickling).
    """

    def __init__(
        self, env: gym.Env, pipeline: TraversabilityPipeline, size: int = 64, resolution_m: float = 0.1
    ) -> None:
        super().__init__(env)
        if not isinstance(env.observation_space, spaces.Dict):
            raise TypeError(f"TraversabilityObservation needs a Dict observation space, got {env.observation_space}")
        if not hasattr(env.unwrapped, "last_frames") or not hasattr(type(env.unwrapped), "base_pose"):
            raise TypeError(
                "TraversabilityObservation needs an env that exposes last_frames and base_pose (e.g. Go2TerrainEnv)"
            )
        if getattr(env.unwrapped, "session", None) is not None and env.unwrapped.session.camera is None:
            raise ValueError("the inner env has no camera; build it with capture_frames=True")
        if pipeline.model is None:
            raise ValueError("the pipeline has no model deployed, so it cannot build a map")
        if int(size) < 1 or not resolution_m > 0:
            raise ValueError(f"size must be >= 1 and resolution_m > 0, got {size}, {resolution_m}")
        self.pipeline = pipeline
        self.size = int(size)
        self.resolution_m = float(resolution_m)
        w = as_weights(pipeline.config.map.weights)
        self._var_layers = [f"var_{p}" for p, wp in zip(INDICATORS, w) if wp > 0]
        self._var_weights = w[w > 0] / w[w > 0].sum()
        offs = (np.arange(self.size) - (self.size - 1) / 2.0) * self.resolution_m
        self._u, self._v = np.meshgrid(offs, offs, indexing="ij")  # base-frame x (axis 0), y (axis 1)
        self.observation_space = spaces.Dict(
            {
                **env.observation_space.spaces,
                "trav_map": spaces.Box(
                    0.0,
                    np.broadcast_to(MAP_CHANNEL_HIGH[:, None, None], (len(MAP_CHANNELS), self.size, self.size)),
                    (len(MAP_CHANNELS), self.size, self.size),
                    np.float32,
                ),
            }
        )

    def __reduce__(self):
        """Pickle by the arguments of :func:`make_map_env` (the pipeline holds a torch model,
        a map and callbacks that are rebuilt rather than copied)."""
        if getattr(self, "_make_kwargs", None) is None:
            raise TypeError("only a TraversabilityObservation built by make_map_env pickles")
        return _rebuild_map_env, (self._make_kwargs,)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        pl = self.pipeline
        pl.map = TraversabilityGridMap(pl.config.map)
        pl.association = AssociationHistory(pl.config.association)
        pl.tracker.reset()
        pl.outcomes.clear()
        return super().reset(seed=seed, options=options)

    def observation(self, observation: dict) -> dict:
        base = self.env.unwrapped
        x, y, _ = base.base_pose
        for frame in base.last_frames:
            self.pipeline.on_frame(frame, robot_xy=(x, y))
        return {**observation, "trav_map": self.crop()}

    def crop(self) -> np.ndarray:
        """The egocentric (3, size, size) crop of the pipeline's map at the current pose."""
        x, y, yaw = self.env.unwrapped.base_pose
        c, s = math.cos(yaw), math.sin(yaw)
        wx = x + c * self._u - s * self._v
        wy = y + s * self._u + c * self._v
        m = self.pipeline.map
        res = m.resolution_m
        ox, oy = m.origin_xy
        nx, ny = m.shape
        ix = np.floor((wx - ox) / res).astype(np.int64)
        iy = np.floor((wy - oy) / res).astype(np.int64)
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        ixc, iyc = np.clip(ix, 0, nx - 1), np.clip(iy, 0, ny - 1)
        tau = m.tau()[ixc, iyc]
        var = sum(wp * m.layer(name)[ixc, iyc] for name, wp in zip(self._var_layers, self._var_weights))
        known = inside & np.isfinite(tau) & np.isfinite(var)
        out = np.zeros((len(MAP_CHANNELS), self.size, self.size), dtype=np.float32)
        out[0][known] = np.clip(tau[known], 0.0, 1.0)
        out[1][known] = np.sqrt(np.maximum(var[known], 0.0))
        out[2][known] = 1.0
        return out


def make_map_env(
    model_path: str | Path,
    backbone: str = "texture",
    map_size: int = 64,
    map_resolution_m: float = 0.1,
    **env_kwargs: Any,
) -> TraversabilityObservation:
    """``Go2TerrainMap-v0``: a :class:`Go2TerrainEnv` (camera on) wrapped with
    :class:`TraversabilityObservation` around a pipeline of ``make_backbone(backbone)`` and
    the model checkpoint at ``model_path``; other keyword arguments go to the env."""
    from traversability.learning.regressor import TraversabilityModel
    from traversability.perception.backbones import make_backbone

    path = Path(model_path)
    if not path.is_file():
        raise FileNotFoundError(f"Go2TerrainMap-v0: model checkpoint '{path}' does not exist")
    model = TraversabilityModel.load(path)
    if model.score is None:
        raise ValueError(f"Go2TerrainMap-v0: model '{path}' has no score normaliser (set_score_reference)")
    bb = make_backbone(backbone)
    if model.config.descriptor_dim != bb.descriptor_dim:
        raise ValueError(
            f"Go2TerrainMap-v0: model '{path}' takes {model.config.descriptor_dim}-d descriptors, "
            f"backbone {backbone!r} gives {bb.descriptor_dim}"
        )
    make_kwargs = dict(
        model_path=str(model_path),
        backbone=backbone,
        map_size=map_size,
        map_resolution_m=map_resolution_m,
        **env_kwargs,
    )
    env_kwargs["capture_frames"] = True
    env = Go2TerrainEnv(**env_kwargs)
    try:
        pipeline = TraversabilityPipeline(bb, model)
        wrapped = TraversabilityObservation(env, pipeline, size=map_size, resolution_m=map_resolution_m)
    except Exception:
        env.close()  # its PyBullet client and texture folder
        raise
    wrapped._make_kwargs = make_kwargs
    return wrapped


def _rebuild_map_env(kwargs: dict[str, Any]) -> TraversabilityObservation:
    return make_map_env(**kwargs)
