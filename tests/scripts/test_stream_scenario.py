"""``stream``'s scenario with ``--data``: the one the recording names, so the report cannot name
another world (scripts.argcheck_commands.stream_scenario). The refusals are bad-input cases."""

from __future__ import annotations

import argparse
import json

from scripts.argcheck_commands import DEFAULT_STREAM_SCENARIO, stream_scenario


def _args(**kw) -> argparse.Namespace:
    return argparse.Namespace(**{"scenario": None, "data": None, **kw})


def test_data_from_a_recording_names_its_scenario(tmp_path):
    (tmp_path / "recording.json").write_text(json.dumps({"key": "k", "scenario": "stream_gentle"}))
    assert stream_scenario(_args(data=tmp_path)) == "stream_gentle"
    assert stream_scenario(_args(data=tmp_path, scenario="stream_gentle")) == "stream_gentle"


def test_without_a_recording_the_flag_or_the_default(tmp_path):
    assert stream_scenario(_args()) == DEFAULT_STREAM_SCENARIO
    assert stream_scenario(_args(data=tmp_path)) == DEFAULT_STREAM_SCENARIO  # DATA without recording.json
    assert stream_scenario(_args(data=tmp_path, scenario="stream_gentle")) == "stream_gentle"
