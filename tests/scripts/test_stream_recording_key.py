"""``go2trav stream`` reuses a recording only when it was made by the same code, scenario and settings."""

from __future__ import annotations

import argparse
import json

import pytest

pytest.importorskip("yaml")

from envs.go2.locomotion import ControllerConfig  # noqa: E402
from envs.world.scenario import load_scenario  # noqa: E402
from scripts import stream, stream_record  # noqa: E402
from scripts.stream_record import recording_key  # noqa: E402
from traversability.contacts.config import ContactTrackerConfig  # noqa: E402
from traversability.contacts.grf import GrfConfig  # noqa: E402


def test_key_depends_on_settings_and_scenario():
    sc = load_scenario("stream")
    base = recording_key(sc, "floor", None, (4.0, 3.0, 1.5), seed=0)
    assert base == recording_key(sc, "floor", ["grass", "gravel", "planks"], (4.0, 3.0, 1.5), seed=0)
    assert base != recording_key(sc, "floor", None, (1.0, 1.0, 0.5), seed=0)
    assert base != recording_key(sc, "floor", ["planks", "gravel", "grass"], (4.0, 3.0, 1.5), seed=0)
    assert base != recording_key(sc, "floor", None, (4.0, 3.0, 1.5), seed=1)
    assert base != recording_key(load_scenario("quick"), "floor", None, (4.0, 3.0, 1.5), seed=0)
    # the controller walks the recording: its backend (or any setting) is part of the key
    assert base == recording_key(sc, "floor", None, (4.0, 3.0, 1.5), seed=0, controller=ControllerConfig())
    compiled = ControllerConfig(backend="compiled")
    assert base != recording_key(sc, "floor", None, (4.0, 3.0, 1.5), seed=0, controller=compiled)
    # so does the contact tracker that finds the recording's contacts
    assert base == recording_key(sc, "floor", None, (4.0, 3.0, 1.5), seed=0, contacts=ContactTrackerConfig())
    fast_grf = ContactTrackerConfig(grf=GrfConfig(backend="compiled"))
    assert base != recording_key(sc, "floor", None, (4.0, 3.0, 1.5), seed=0, contacts=fast_grf)


def _args():
    return argparse.Namespace(scenario="stream", initial_surface="floor", order=None, quick=True)


def test_a_stale_recording_is_moved_aside_and_recorded_anew(tmp_path, monkeypatch):
    calls = []

    def fake_record(scenario, out, initial_surface, order, *minutes, seed, controller=None, contacts=None):
        calls.append(minutes)
        out.mkdir(parents=True, exist_ok=True)
        key = recording_key(scenario, initial_surface, order, minutes, seed, controller=controller, contacts=contacts)
        (out / "recording.json").write_text(json.dumps({"key": key}))
        return {}

    monkeypatch.setattr(stream_record, "record_stream", fake_record)
    data = tmp_path / "data"
    data.mkdir()
    (data / "recording.json").write_text(json.dumps({"key": "made-by-old-code"}))
    (data / "old_shard.npz").write_bytes(b"old contacts")

    assert stream._record(_args(), tmp_path) == data
    assert calls == [(1.0, 1.0, 0.5, 1.0)]  # initial, phase, test and anchor minutes (--quick)
    assert (tmp_path / "data.stale" / "old_shard.npz").read_bytes() == b"old contacts"  # kept, not lost
    # the same code and settings: reused, not recorded again
    assert stream._record(_args(), tmp_path) == data
    assert len(calls) == 1


def test_an_unfinished_recording_is_moved_aside_not_added_to(tmp_path, monkeypatch):
    """OUT/data with shards but no recording.json (a run killed mid-recording): the new recording
    goes into an empty folder; before, its shards were numbered on after the old ones and the
    mixture was approved by the new recording.json."""
    seen = []

    def fake_record(scenario, out, initial_surface, order, *minutes, seed, controller=None, contacts=None):
        seen.append(sorted(p.name for p in out.rglob("*")) if out.exists() else [])
        out.mkdir(parents=True, exist_ok=True)
        (out / "recording.json").write_text("{}")
        return {}

    monkeypatch.setattr(stream_record, "record_stream", fake_record)
    partial = tmp_path / "data" / "initial"
    partial.mkdir(parents=True)
    (partial / "shard_000000.npz").write_bytes(b"half a walk")
    stream._record(_args(), tmp_path)
    assert seen == [[]]  # recorded into an empty folder
    assert (tmp_path / "data.stale" / "initial" / "shard_000000.npz").read_bytes() == b"half a walk"
