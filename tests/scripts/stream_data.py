"""Synthetic stream-study data for the stream tests: shards on disk, the lr grid they need."""

from __future__ import annotations

from pathlib import Path

from traversability.learning.dataset import ShardWriter

#: the synthetic world's model is far more confident (J ~ 0.1) than the recorded one, so its
#: null candidates need smaller rates than the default grid holds. Its null-candidate medians
#: (signed, one seed of the fixture): 1e-5: 5.4 %, 1e-6: 1.1 %, 1e-7: 0.054 %, 1e-8: 0.005 %, so
#: the rule picks 1e-7 with a rate on each side; each lr of the grid costs K null candidates
#: in every stream test, so it holds no more rates than that
SYNTHETIC_GRID = [1e-5, 1e-6, 1e-7, 1e-8]


def write_shards(folder: Path, parts):
    with ShardWriter(folder, shard_size=100) as w:
        for s in parts:
            for i in range(len(s)):
                w.append(s.X[i], s.Y[i], s.C[i], s.session_id[i], s.stamp_s[i], s.foot[i], s.x[i], s.y[i], s.surface[i])


def nosens_config(tmp_path: Path) -> Path:
    """A `--config` file without the lr sensitivity table."""
    p = tmp_path / "nosens.yaml"
    p.write_text("sensitivity_lrs: []\n")
    return p


def stream_on_data(data_dir: Path, out: Path, *extra: str, seeds: str = "42", config: str = "config.yaml") -> int:
    """``go2trav stream --quick`` on the synthetic recording ``data_dir`` with its ``config`` file
    (a name in ``data_dir``) and ``extra`` flags; returns the exit code."""
    from scripts.cli import main

    argv = ["stream", "--data", str(data_dir), "--out", str(out), "--seeds", seeds, "--quick", *extra]
    return main(argv + ["--config", str(data_dir / config)])
