"""Fixtures of the stream-study tests (test_stream_study, test_stream_calibration)."""

import pytest

from scripts.experiments.synthetic_stream import make_study_sets
from tests.scripts.stream_data import SYNTHETIC_GRID, write_shards


@pytest.fixture(scope="module")
def sets():
    return make_study_sets(seed=1, n_initial=240, n_anchor=300, n_stream=(130, 130, 130), n_test=60)


@pytest.fixture(scope="module")
def data_dir(sets, tmp_path_factory):
    root = tmp_path_factory.mktemp("stream_data")
    write_shards(root / "initial", [sets["initial"]])
    write_shards(root / "anchor", [sets["anchor"]])
    write_shards(root / "stream", [sets["stream"]])
    write_shards(root / "test", list(sets["tests"].values()))
    (root / "config.yaml").write_text(
        f"continual: {{lr_grid: {SYNTHETIC_GRID}}}\nsensitivity_lrs: []\noptimizer_table: false\n"
    )
    (root / "config_sens.yaml").write_text(f"continual: {{lr_grid: {SYNTHETIC_GRID}}}\n")
    return root
