"""Recordings of a closed-loop trial: a ROS 2 MCAP file for Foxglove / RViz and a chase-view mp4.

The closed loop (:mod:`scripts.closed_loop`) holds one :class:`TrialObserver` and calls it
at four points: :meth:`~TrialObserver.start` after the robot is placed, :meth:`~TrialObserver.on_tick`
with every control tick's robot state, :meth:`~TrialObserver.on_plan` when it adopts a new
path, and :meth:`~TrialObserver.close` at the end (returns the files written). Everything
else lives here, so the loop does not change with what is recorded.

:class:`McapRecorder` (``trials --record mcap``; extra ``record``: ``mcap``,
``mcap-ros2-support``) writes one ``.mcap`` with ROS 2 schemas (:mod:`scripts.ros2_schemas`)
and sim time as the log time and header stamp:

| topic | type | rate |
| --- | --- | --- |
| ``/tf`` | ``tf2_msgs/TFMessage``: ``odom`` -> ``base`` | 50 Hz |
| ``/traversability`` | ``nav_msgs/OccupancyGrid`` in ``odom``: 100 (1 - tau), -1 unknown | 1 Hz |
| ``/plan`` | ``nav_msgs/Path`` in ``odom`` | each adopted path |
| ``/camera/image/compressed`` | ``sensor_msgs/CompressedImage`` (JPEG, body camera) | 2 Hz |
| ``/touchdowns`` | ``visualization_msgs/MarkerArray``: one sphere per new foot touchdown, | as they |
|  | green (planar slip 0) to red (>= ``SLIP_RED_M``); grey when the slip is unknown | complete |

:class:`~scripts.recording_video.VideoRecorder` (``trials --video``; ``imageio`` + ``imageio-ffmpeg``) writes an H.264
mp4 of the chase view at 10 frames per sim second, with the current tau map as an inset
(top right; unknown grey, the robot a black dot).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

import numpy as np

from scripts.recording_clock import IMAGE_HZ, MAP_HZ, SLIP_RED_M, TF_HZ, Every
from scripts.recording_video import VideoRecorder
from scripts.rollout import BaseCallback
from scripts.ros2_schemas import MARKER_ADD, MARKER_SPHERE


class TrialObserver(Protocol):
    def start(self, session) -> None: ...
    def on_tick(self, state) -> None: ...
    def on_plan(self, t_s: float, path: np.ndarray) -> None: ...
    def close(self) -> dict[str, str]: ...
    def discard(self) -> None: ...  # a trial that crashed or was interrupted: leave nothing behind


def _stamp(t_s: float) -> dict:
    ns = round(t_s * 1e9)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _yaw_quat(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def slip_colour(planar_slip_m: float) -> dict:
    """RGBA of a touchdown marker: green at 0 slip to red at ``SLIP_RED_M``; grey when unknown."""
    if not math.isfinite(planar_slip_m):
        return {"r": 0.6, "g": 0.6, "b": 0.6, "a": 1.0}
    t = min(max(planar_slip_m / SLIP_RED_M, 0.0), 1.0)
    return {"r": t, "g": 1.0 - t, "b": 0.0, "a": 1.0}


def occupancy_data(tau: np.ndarray) -> np.ndarray:
    """OccupancyGrid data (row-major, row = y) of a tau grid [ix, iy]: 100 (1 - tau), -1 unknown."""
    t = np.asarray(tau, dtype=np.float64)
    cost = np.where(np.isfinite(t), np.rint(100.0 * (1.0 - np.clip(np.nan_to_num(t), 0.0, 1.0))), -1)
    return cost.astype(np.int8).T.reshape(-1)


class McapRecorder:
    """ROS 2 MCAP recording of one trial (topics in the module docstring)."""

    def __init__(
        self,
        path: str | os.PathLike,
        pipeline,
        tau_now: Callable[[], np.ndarray],
        resolution_m: float,
        camera_config=None,
    ) -> None:
        import io

        from mcap_ros2.writer import Writer

        from scripts.ros2_schemas import msgdef

        self.path = Path(path)
        self.pipeline = pipeline
        self.tau_now = tau_now
        self.resolution_m = float(resolution_m)
        self.camera_config = camera_config
        self._buf = io.BytesIO()
        self._writer = Writer(self._buf)
        self._schemas = {
            # the schema's name as ROS 2 spells a message type (MCAP's ros2msg: "sensor_msgs/msg/Image")
            name: self._writer.register_msgdef(name.replace("/", "/msg/", 1), msgdef(name))
            for name in (
                "tf2_msgs/TFMessage",
                "nav_msgs/OccupancyGrid",
                "nav_msgs/Path",
                "sensor_msgs/CompressedImage",
                "visualization_msgs/MarkerArray",
            )
        }
        self._tf, self._map, self._image = Every(TF_HZ), Every(MAP_HZ), Every(IMAGE_HZ)
        self._pending: list = []  # contact outcomes since the last tick (pipeline.on_outcome)
        self._marker_id = 0
        self._camera = None
        self.counts: dict[str, int] = {}

    def _write(self, topic: str, schema: str, t_s: float, msg: dict) -> None:
        ns = round(t_s * 1e9)
        self._writer.write_message(
            topic, self._schemas[schema], msg, log_time=ns, publish_time=ns, sequence=self.counts.get(topic, 0)
        )
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def start(self, session) -> None:
        from envs.go2.camera import BodyCamera, CameraConfig

        self.pipeline.on_outcome.append(self._pending.append)
        # the trial's own camera when it has one, else the same body camera for the recording only
        self._camera = session.camera or BodyCamera(session.client_id, self.camera_config or CameraConfig())
        self.on_tick(session.state)

    def on_tick(self, state) -> None:
        t = float(state.stamp_s)
        if self._tf.due(t):
            q = state.base_quat
            self._write(
                "/tf",
                "tf2_msgs/TFMessage",
                t,
                {
                    "transforms": [
                        {
                            "header": {"stamp": _stamp(t), "frame_id": "odom"},
                            "child_frame_id": "base",
                            "transform": {
                                "translation": dict(zip("xyz", map(float, state.base_pos))),
                                "rotation": dict(zip("xyzw", map(float, q))),
                            },
                        }
                    ]
                },
            )
        if self._map.due(t):
            self._write_map(t)
        if self._image.due(t):
            self._write_image(t, state)
        if self._pending:
            self._write_touchdowns(t, self._pending)
            self._pending.clear()

    def _write_map(self, t: float) -> None:
        tau = np.asarray(self.tau_now())
        nx, ny = tau.shape
        self._write(
            "/traversability",
            "nav_msgs/OccupancyGrid",
            t,
            {
                "header": {"stamp": _stamp(t), "frame_id": "odom"},
                "info": {
                    "map_load_time": _stamp(t),
                    "resolution": self.resolution_m,
                    "width": nx,
                    "height": ny,
                    "origin": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _yaw_quat(0.0)},
                },
                "data": occupancy_data(tau).tolist(),
            },
        )

    def _write_image(self, t: float, state) -> None:
        import cv2

        frame = self._camera.capture(t, state.base_pos, state.base_quat)
        ok, jpg = cv2.imencode(".jpg", cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 85])
        if ok:
            self._write(
                "/camera/image/compressed",
                "sensor_msgs/CompressedImage",
                t,
                {"header": {"stamp": _stamp(t), "frame_id": "camera"}, "format": "jpeg", "data": jpg.tobytes()},
            )

    def _write_touchdowns(self, t: float, outcomes) -> None:
        markers = []
        for oc in outcomes:
            x, y = (float(v) for v in oc.touchdown_pos_odom[:2])
            z = float(oc.touchdown_pos_odom[2]) if len(oc.touchdown_pos_odom) > 2 else 0.0
            markers.append(
                {
                    "header": {"stamp": _stamp(float(oc.touchdown_s)), "frame_id": "odom"},
                    "ns": "touchdowns",
                    "id": self._marker_id,
                    "type": MARKER_SPHERE,
                    "action": MARKER_ADD,
                    "pose": {"position": {"x": x, "y": y, "z": z}, "orientation": _yaw_quat(0.0)},
                    "scale": {"x": 0.05, "y": 0.05, "z": 0.05},
                    "color": slip_colour(float(oc.planar_slip_m)),
                    "lifetime": {"sec": 0, "nanosec": 0},
                    "frame_locked": False,
                }
            )
            self._marker_id += 1
        self._write("/touchdowns", "visualization_msgs/MarkerArray", t, {"markers": markers})

    def on_plan(self, t_s: float, path: np.ndarray) -> None:
        header = {"stamp": _stamp(t_s), "frame_id": "odom"}
        poses = [
            {
                "header": header,
                "pose": {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": _yaw_quat(float(yaw))},
            }
            for x, y, yaw in np.asarray(path)[:, :3]
        ]
        self._write("/plan", "nav_msgs/Path", t_s, {"header": header, "poses": poses})

    def close(self) -> dict[str, str]:
        from common.atomic import write_bytes_atomic

        if self._pending.append in self.pipeline.on_outcome:
            self.pipeline.on_outcome.remove(self._pending.append)
        self._writer.finish()
        write_bytes_atomic(self.path, self._buf.getvalue())
        return {"mcap": str(self.path)}

    def discard(self) -> None:
        """Drop the recording (it lives in memory until :meth:`close`)."""
        if self._pending.append in self.pipeline.on_outcome:
            self.pipeline.on_outcome.remove(self._pending.append)


class Observers:
    """Several observers behind one: each hook goes to all of them."""

    def __init__(self, observers: list[TrialObserver]) -> None:
        self.observers = observers

    def start(self, session) -> None:
        for o in self.observers:
            o.start(session)

    def on_tick(self, state) -> None:
        for o in self.observers:
            o.on_tick(state)

    def on_plan(self, t_s: float, path: np.ndarray) -> None:
        for o in self.observers:
            o.on_plan(t_s, path)

    def close(self) -> dict[str, str]:
        files: dict[str, str] = {}
        for o in self.observers:
            files.update(o.close())
        return files

    def discard(self) -> None:
        for o in self.observers:
            o.discard()


def trial_observer(
    record_dir: str | None,
    record: tuple[str, ...],
    name: str,
    pipeline,
    tau_now: Callable[[], np.ndarray],
    resolution_m: float,
) -> Observers | None:
    """The observers a trial asked for (``record`` holds ``"mcap"`` and/or ``"video"``), or None."""
    if not record_dir or not record:
        return None
    out = Path(record_dir)
    obs: list[TrialObserver] = []
    if "mcap" in record:
        obs.append(McapRecorder(out / "recordings" / f"{name}.mcap", pipeline, tau_now, resolution_m))
    if "video" in record:
        obs.append(VideoRecorder(out / "videos" / f"{name}.mp4", tau_now, resolution_m))
    return Observers(obs)


class RecordingCallback(BaseCallback):
    """Attaches a :class:`TrialObserver` to :func:`scripts.rollout.drive`: ``start`` before the
    first tick, ``on_tick`` after every tick, and ``on_plan`` whenever the navigator adopts a
    new path. ``close`` stays with the caller, who returns the files it wrote."""

    def __init__(self, observer: TrialObserver, navigator) -> None:
        self.observer, self.navigator = observer, navigator
        self._path = None

    def on_rollout_start(self, session, pipeline) -> None:
        self.observer.start(session)

    def on_step(self, state) -> bool:
        path = self.navigator.path
        if path is not None and path is not self._path:
            self._path = path
            self.observer.on_plan(float(state.stamp_s), path)
        self.observer.on_tick(state)
        return True
