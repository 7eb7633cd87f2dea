"""trials --record mcap / --video: a ROS 2 recording read back with the mcap reader and the
ROS 2 decoder (topics, schemas, counts, timestamps) and a decodable mp4 per trial."""

from __future__ import annotations

import json
import math
from collections import defaultdict

import numpy as np
import pytest

from scripts.cli import main
from scripts.recording import SLIP_RED_M, occupancy_data, slip_colour

pytest.importorskip("mcap_ros2")

TOPICS = {  # schema names as ROS 2 spells the types (MCAP's ros2msg registry: "sensor_msgs/msg/PointCloud2")
    "/tf": "tf2_msgs/msg/TFMessage",
    "/traversability": "nav_msgs/msg/OccupancyGrid",
    "/plan": "nav_msgs/msg/Path",
    "/camera/image/compressed": "sensor_msgs/msg/CompressedImage",
    "/touchdowns": "visualization_msgs/msg/MarkerArray",
}


def read_recording(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    msgs = defaultdict(list)
    schemas = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros in reader.iter_decoded_messages():
            schemas[channel.topic] = schema.name
            msgs[channel.topic].append((message.log_time, ros))
    return schemas, msgs


def _stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def test_trials_record_mcap_and_video(tmp_path):
    import cv2

    out = tmp_path / "t"
    assert (
        main(
            [
                "trials",
                "--scenario",
                "quick",
                "--methods",
                "naive",
                "--trials",
                "1",
                "--max-time",
                "3",
                "--record",
                "mcap",
                "--video",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    trial = json.loads((out / "trials.jsonl").read_text().splitlines()[0])
    T = trial["time_s"]
    assert trial["recordings"] == {
        "mcap": str((out / "recordings" / "naive_trial0.mcap").resolve()),
        "video": str((out / "videos" / "naive_trial0.mp4").resolve()),
    }
    schemas, msgs = read_recording(out / "recordings" / "naive_trial0.mcap")
    assert schemas == TOPICS
    end_ns = round(T * 1e9)
    for topic, items in msgs.items():
        times = [t for t, _ in items]
        assert times == sorted(times) and 0 <= times[0] and times[-1] <= end_ns, topic
    # rates: /tf 50 Hz, map 1 Hz, images 2 Hz, from t = 0 on
    assert abs(len(msgs["/tf"]) - (50 * T + 1)) <= 1
    assert len(msgs["/traversability"]) == math.floor(T) + 1
    assert abs(len(msgs["/camera/image/compressed"]) - (2 * T + 1)) <= 1
    assert len(msgs["/plan"]) >= 1
    # /tf: odom -> base at the robot's start, header stamp = log time
    t0, tf0 = msgs["/tf"][0]
    tr = tf0.transforms[0]
    assert tr.header.frame_id == "odom" and tr.child_frame_id == "base" and _stamp_ns(tr.header) == t0
    assert math.hypot(tr.transform.translation.x - 1.0, tr.transform.translation.y - 3.0) < 0.1
    # the occupancy grid covers the 8 x 6 m world at 0.1 m; naive: tau = 1 everywhere -> cost 0
    grid = msgs["/traversability"][-1][1]
    assert (grid.info.width, grid.info.height, grid.info.resolution) == (80, 60, pytest.approx(0.1))
    assert len(grid.data) == 80 * 60 and set(grid.data) == {0}
    # the plan ends at the goal
    plan = msgs["/plan"][0][1]
    assert plan.header.frame_id == "odom" and len(plan.poses) > 5
    assert math.hypot(plan.poses[-1].pose.position.x - 7.0, plan.poses[-1].pose.position.y - 3.0) < 1e-6
    # images decode to the body camera's size
    img = cv2.imdecode(np.frombuffer(bytes(msgs["/camera/image/compressed"][-1][1].data), np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (288, 288, 3) and msgs["/camera/image/compressed"][-1][1].format == "jpeg"
    # one marker per foot touchdown of the trial, ids unique, coloured by planar slip
    markers = [m for _, arr in msgs["/touchdowns"] for m in arr.markers]
    assert len(markers) == trial["touchdowns"] > 4
    assert len({m.id for m in markers}) == len(markers)
    assert all(m.header.frame_id == "odom" for m in markers)
    assert all(
        abs(m.color.r + m.color.g - 1) < 1e-6 or (m.color.r, m.color.g) == pytest.approx((0.6, 0.6)) for m in markers
    )
    # video: 10 frames per sim second from t = 0, chase view 320 x 240
    cap = cv2.VideoCapture(str(out / "videos" / "naive_trial0.mp4"))
    frames = []
    ok, f = cap.read()
    while ok:
        frames.append(f)
        ok, f = cap.read()
    assert abs(len(frames) - (10 * T + 1)) <= 1 and frames[0].shape == (240, 320, 3)


def test_occupancy_and_colour_conventions():
    tau = np.array([[1.0, np.nan], [0.25, 0.0], [0.5, 1.0]])  # [ix, iy]: 3 x 2
    data = occupancy_data(tau)
    assert data.dtype == np.int8
    np.testing.assert_array_equal(data, [0, 75, 50, -1, 100, 0])  # row-major, row = y
    assert slip_colour(0.0) == {"r": 0.0, "g": 1.0, "b": 0.0, "a": 1.0}
    assert slip_colour(2 * SLIP_RED_M)["r"] == 1.0 and slip_colour(float("nan"))["r"] == 0.6


def test_recording_does_not_change_the_trial(tmp_path):
    """The recorder only reads state and renders: the same trial with and without it is identical."""
    argv = ["trials", "--scenario", "quick", "--methods", "naive", "--trials", "1", "--max-time", "2"]
    assert main(argv + ["--out", str(tmp_path / "plain")]) == 0
    assert main(argv + ["--record", "mcap", "--video", "--out", str(tmp_path / "rec")]) == 0
    plain, rec = (json.loads((tmp_path / d / "trials.jsonl").read_text().splitlines()[0]) for d in ("plain", "rec"))
    for key in ("trajectory", "touchdowns", "e_bad_pct", "path_length_m", "time_s"):
        assert plain[key] == rec[key], key


def test_a_discarded_video_leaves_no_file(tmp_path):
    """A trial that crashes or is interrupted discards its recorders: the video's temporary file
    goes (it was left behind), and no video appears under its final name."""
    pytest.importorskip("imageio_ffmpeg")
    import numpy as np

    from scripts.recording_video import VideoRecorder

    frame = np.zeros((240, 320, 3), np.uint8)
    kept = VideoRecorder(tmp_path / "kept" / "clp_trial0.mp4", lambda: np.zeros((4, 4)), 0.1)
    kept._out.append_data(frame)
    kept.close()
    assert [f.name for f in (tmp_path / "kept").iterdir()] == ["clp_trial0.mp4"]
    dropped = VideoRecorder(tmp_path / "videos" / "clp_trial0.mp4", lambda: np.zeros((4, 4)), 0.1)
    dropped._out.append_data(frame)
    dropped.discard()
    assert list((tmp_path / "videos").iterdir()) == []
