"""The chase-view mp4 of a closed-loop trial (``trials --video``; see :mod:`scripts.recording`)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from scripts.recording_clock import MAP_HZ, VIDEO_FPS, VIDEO_SIZE, Every


class VideoRecorder:
    """Chase-view mp4 of one trial with the tau map inset (module docstring)."""

    def __init__(
        self,
        path: str | os.PathLike,
        tau_now: Callable[[], np.ndarray],
        resolution_m: float,
        size: tuple[int, int] = VIDEO_SIZE,
        fps: float = VIDEO_FPS,
    ) -> None:
        import imageio.v2 as imageio

        from envs.gym.chase_camera import chase_camera

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.stem}.tmp.mp4")
        self._out = imageio.get_writer(
            str(self._tmp),
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=16,
            ffmpeg_log_level="error",
        )
        self.tau_now = tau_now
        self.resolution_m = float(resolution_m)
        self.camera = chase_camera(*size)
        self._every = Every(fps)
        self._inset_every = Every(MAP_HZ)
        self._inset: np.ndarray | None = None
        self._client_id: int | None = None
        self.frames = 0

    def start(self, session) -> None:
        self._client_id = session.client_id
        self.on_tick(session.state)

    def _tau_rgb(self) -> np.ndarray:
        import matplotlib

        tau = np.asarray(self.tau_now(), dtype=np.float64)
        lut = matplotlib.colormaps["RdYlGn"](np.linspace(0, 1, 256))[:, :3]
        idx = np.rint(np.clip(np.nan_to_num(tau), 0, 1) * 255).astype(np.int64)
        rgb = np.where(np.isfinite(tau)[..., None], lut[idx], 0.6)
        return (255 * rgb).astype(np.uint8).transpose(1, 0, 2)[::-1]  # rows: y from the top

    def on_tick(self, state) -> None:
        import cv2

        from envs.session import yaw_of

        t = float(state.stamp_s)
        if self._inset_every.due(t):
            self._inset = self._tau_rgb()
        if not self._every.due(t):
            return
        from envs.gym.chase_camera import chase_view

        img = chase_view(self._client_id, state.base_pos, yaw_of(state), self.camera).copy()
        if self._inset is not None:
            h, w = img.shape[:2]
            ny, nx = self._inset.shape[:2]
            iw = max(8, w // 3)
            ih = max(4, round(iw * ny / nx))
            inset = cv2.resize(self._inset, (iw, ih), interpolation=cv2.INTER_NEAREST)
            px = int(state.base_pos[0] / (nx * self.resolution_m) * iw)
            py = int((1.0 - state.base_pos[1] / (ny * self.resolution_m)) * ih)
            cv2.circle(inset, (px, py), 2, (0, 0, 0), -1)
            img[2 : 2 + min(ih, h - 2), w - iw - 2 : w - 2] = inset[: h - 2]
        self._out.append_data(img)
        self.frames += 1

    def on_plan(self, t_s: float, path: np.ndarray) -> None:
        pass

    def close(self) -> dict[str, str]:
        self._out.close()
        os.replace(self._tmp, self.path)
        return {"video": str(self.path)}

    def discard(self) -> None:
        """Close the writer and delete the temporary file: no half-written video is left."""
        try:
            self._out.close()
        finally:
            self._tmp.unlink(missing_ok=True)
