"""The bad-input table: every case goes through the real CLI (``scripts.cli.main``) and must end
with exit status 2, one line on stderr naming the flag or key, no traceback, and nothing
written into ``--out``. Every case fails before work starts, so the table is cheap."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scripts.cli import main
from traversability.learning.dataset import ShardWriter

ROOT = Path(__file__).resolve().parents[2]

QUICK = (ROOT / "envs" / "scenarios" / "quick.yaml").read_text()


def _scenario(**replace) -> str:
    """The built-in quick world with top-level lines replaced (key -> new YAML text of the line)."""
    lines = []
    for line in QUICK.splitlines():
        key = line.split(":", 1)[0]
        lines.append(replace.pop(key) if key in replace and not line.startswith(" ") else line)
    return "\n".join(lines + list(replace.values())) + "\n"


def _shards(folder: Path, n: int = 40, poison: float | None = None) -> Path:
    rng = np.random.default_rng(0)
    with ShardWriter(folder, shard_size=20) as w:
        for i in range(n):
            w.append(rng.normal(size=384), [0.01, 100, 0.3, 1.0, 500], np.ones(5), "s", i * 0.01, i % 4, 0, 0, "floor")
    if poison is not None:  # a non-finite row written behind the writer's back
        p = sorted(folder.glob("shard_*.npz"))[-1]
        z = dict(np.load(p))
        z["X"][3, 7] = poison
        np.savez(p, **z)
    return folder


@pytest.fixture(scope="module")
def files(tmp_path_factory, tiny_model_path):
    d = tmp_path_factory.mktemp("inputs")
    model = Path(tiny_model_path)
    (d / "truncated.pt").write_bytes(model.read_bytes()[: len(model.read_bytes()) // 2])
    (d / "text.pt").write_text("not a checkpoint\n")
    (d / "folder.pt").mkdir()
    scen = {
        "notutf8": QUICK.encode() + b"# caf\xe9\n",
        "huge": _scenario(size="size: [10000.0, 10000.0]").encode(),
        "fric1e9": QUICK.replace("friction: 0.3", "friction: 1e9").encode(),
        "fricbig": QUICK.replace("friction: 0.3", "friction: 1.0e+9").encode(),
        "fric0": QUICK.replace("friction: 0.3", "friction: 0").encode(),
        "wall": _scenario(walls="walls:\n  - {rect: [1.3, 2.0, 1.5, 4.0]}").encode(),
        "edge": _scenario(start="start: [0.2, 3.0, 0.0]").encode(),
        "goalyaw": _scenario(goal="goal:  [7.7, 3.0, 0.0]").encode(),
        "malformed": b"name: [unclosed\n",
        "toplist": b"- 1\n- 2\n",
        "nansize": _scenario(size="size: [.nan, 6.0]").encode(),
        "unknownsurf": QUICK.replace("{surface: ice", "{surface: mud").encode(),
    }
    for name, data in scen.items():
        (d / f"{name}.yaml").write_bytes(data)
    (d / "cfg_malformed.yaml").write_text("train: [unclosed\n")
    (d / "cfg_list.yaml").write_text("- 1\n")
    (d / "cfg_unknown.yaml").write_text("optimiser: {lr: 1}\n")
    (d / "cfg_epochs.yaml").write_text("train: {max_epochs: -1}\n")
    (d / "cfg_costmap_list.yaml").write_text("costmap: [1, 2]\n")
    (d / "cfg_notutf8.yaml").write_bytes(b"train: {}\n# \xff\n")
    (d / "a_file").write_text("x")
    (d / "nonempty").mkdir()
    (d / "nonempty" / "earlier.json").write_text("{}")
    (d / "empty").mkdir()
    (d / "other_campaign").mkdir()  # a campaign folder of another campaign, for campaign --resume
    (d / "other_campaign" / "campaign.json").write_text('{"scenario": "stream"}')
    np.savez(d / "nokeys.npz", foo=np.zeros(3))
    (d / "prims.json").write_text("{not json")
    _shards(d / "good")
    _shards(d / "inf", poison=np.inf)
    _shards(d / "nan", poison=np.nan)
    trunc = _shards(d / "trunc")
    p = sorted(trunc.glob("shard_*.npz"))[0]
    p.write_bytes(p.read_bytes()[:200])
    # a collect folder with an unreadable shard, for --append
    (d / "append_bad").mkdir()
    (d / "append_bad" / "shard_000000.npz").write_bytes(b"PK\x03\x04 cut short")
    _shards(d / "append_taken")
    return {"d": str(d), "model": str(model)}


OUT = "{out}"
SC = ["--scenario", "quick"]
# (id, argv, text the single stderr line must contain)
CASES = [
    # argparse's own errors, one line
    ("unknown-command", ["nosuch"], "invalid choice"),
    ("missing-required", ["collect", "--out", OUT], "--minutes"),
    ("not-a-number", ["collect", "--minutes", "abc", "--out", OUT], "--minutes"),
    ("missing-value", ["train", "--out", OUT, "--data"], "--data"),
    (
        "exclusive",
        ["walk", "--friction", "1", "--scenario", "quick", "--cmd", "0,0,0", "--duration", "1", "--out", OUT],
        "--scenario",
    ),
    ("walk-no-cmd", ["walk", "--friction", "1", "--duration", "1", "--out", OUT], "--cmd"),
    ("bad-choice", ["collect", "--backbone", "vgg", "--minutes", "1", "--out", OUT], "--backbone"),
    # collect
    ("collect-minutes-nan", ["collect", *SC, "--minutes", "nan", "--out", OUT], "--minutes"),
    ("collect-minutes-inf", ["collect", *SC, "--minutes", "inf", "--out", OUT], "--minutes"),
    ("collect-minutes-neg", ["collect", *SC, "--minutes", "-1", "--out", OUT], "--minutes"),
    ("collect-minutes-0", ["collect", *SC, "--minutes", "0", "--out", OUT], "--minutes"),
    ("collect-speed-neg", ["collect", *SC, "--minutes", "1", "--speed", "-1", "--out", OUT], "--speed"),
    ("collect-speed-0", ["collect", *SC, "--minutes", "1", "--speed", "0", "--out", OUT], "--speed"),
    ("collect-speed-9", ["collect", *SC, "--minutes", "1", "--speed", "9", "--out", OUT], "--speed"),
    ("collect-views-0", ["collect", *SC, "--minutes", "1", "--views", "0", "--out", OUT], "--views"),
    ("collect-views-1000", ["collect", *SC, "--minutes", "1", "--views", "1000", "--out", OUT], "--views"),
    ("collect-seed-neg", ["collect", *SC, "--minutes", "1", "--seed", "-1", "--out", OUT], "--seed"),
    ("collect-session-empty", ["collect", *SC, "--minutes", "1", "--session-id", " ", "--out", OUT], "--session-id"),
    (
        "collect-append-unreadable",
        ["collect", *SC, "--minutes", "0.1", "--append", "--out", "{d}/append_bad"],
        "shard_000000.npz",
    ),
    (
        "collect-append-taken-id",
        ["collect", *SC, "--minutes", "0.1", "--append", "--session-id", "s", "--out", "{d}/append_taken"],
        "--session-id",
    ),
    # scenarios
    ("scenario-unknown", ["collect", "--scenario", "nowhere", "--minutes", "1", "--out", OUT], "scenario 'nowhere'"),
    ("scenario-missing", ["collect", "--scenario", "{d}/none.yaml", "--minutes", "1", "--out", OUT], "does not exist"),
    ("scenario-not-utf8", ["world", "--scenario", "{d}/notutf8.yaml", "--out", OUT], "not UTF-8"),
    ("scenario-huge", ["world", "--scenario", "{d}/huge.yaml", "--out", OUT], "'size'"),
    ("scenario-yaml11-1e9", ["world", "--scenario", "{d}/fric1e9.yaml", "--out", OUT], "surfaces.ice.friction"),
    ("scenario-friction-1e9", ["world", "--scenario", "{d}/fricbig.yaml", "--out", OUT], "surfaces.ice.friction"),
    (
        "scenario-friction-0",
        ["collect", "--scenario", "{d}/fric0.yaml", "--minutes", "1", "--out", OUT],
        "surfaces.ice.friction",
    ),
    (
        "scenario-start-by-wall",
        ["walk", "--scenario", "{d}/wall.yaml", "--duration", "1", "--cmd", "0,0,0", "--out", OUT],
        "'start'",
    ),
    (
        "scenario-start-at-edge",
        ["trials", "--scenario", "{d}/edge.yaml", "--methods", "oracle", "--out", OUT],
        "'start'",
    ),
    ("scenario-goal-footprint", ["plan", "--scenario", "{d}/goalyaw.yaml", "--oracle", "--out", OUT], "'goal'"),
    (
        "scenario-malformed",
        ["map", "--scenario", "{d}/malformed.yaml", "--model", "{model}", "--minutes", "1", "--out", OUT],
        "not valid YAML",
    ),
    ("scenario-top-list", ["rl", "--scenario", "{d}/toplist.yaml", "--steps", "10", "--out", OUT], "<top level>"),
    ("scenario-nan-size", ["world", "--scenario", "{d}/nansize.yaml", "--out", OUT], "size"),
    ("scenario-unknown-surface", ["world", "--scenario", "{d}/unknownsurf.yaml", "--out", OUT], "patches[0].surface"),
    # --out
    ("out-is-file", ["collect", *SC, "--minutes", "1", "--out", "{d}/a_file"], "--out"),
    ("out-under-file", ["world", *SC, "--out", "{d}/a_file/sub"], "--out"),
    ("out-read-only", ["train", "--data", "{d}/good", "--out", "/proc/go2trav_out"], "--out"),
    ("out-not-empty", ["world", *SC, "--out", "{d}/nonempty"], "--out"),
    ("out-not-empty-train", ["train", "--data", "{d}/good", "--out", "{d}/nonempty"], "--out"),
    ("out-overwrite-input-inside", ["train", "--data", "{d}/good", "--overwrite", "--out", "{d}"], "--data"),
    ("out-is-file-map", ["map", *SC, "--model", "{model}", "--minutes", "1", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-trials", ["trials", *SC, "--methods", "oracle", "--out", "{d}/a_file"], "--out"),
    (
        "out-is-file-walk",
        ["walk", "--friction", "1", "--duration", "1", "--cmd", "0,0,0", "--out", "{d}/a_file"],
        "--out",
    ),
    ("out-is-file-plan", ["plan", *SC, "--oracle", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-rl", ["rl", "--steps", "10", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-stream", ["stream", "--synthetic", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-reproduce", ["reproduce", "--quick", "--out", "{d}/a_file"], "--out"),
    ("out-not-empty-reproduce", ["reproduce", "--quick", "--out", "{d}/nonempty"], "--out"),
    ("out-bench-is-folder", ["bench", "world", "--out", "{d}/empty"], "--out"),
    ("out-bench-under-file", ["bench", "world", "--out", "{d}/a_file/b.json"], "--out"),
    # map
    ("map-no-model", ["map", *SC, "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-missing", ["map", *SC, "--model", "{d}/none.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-truncated", ["map", *SC, "--model", "{d}/truncated.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-text", ["map", *SC, "--model", "{d}/text.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-folder", ["map", *SC, "--model", "{d}/folder.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-minutes-nan", ["map", *SC, "--model", "{model}", "--minutes", "nan", "--out", OUT], "--minutes"),
    ("map-speed-inf", ["map", *SC, "--model", "{model}", "--minutes", "1", "--speed", "inf", "--out", OUT], "--speed"),
    (
        "map-lambda-neg",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--fusion-lambda", "-1", "--out", OUT],
        "--fusion-lambda",
    ),
    (
        "map-lambda-nan",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--fusion-lambda", "nan", "--out", OUT],
        "--fusion-lambda",
    ),
    (
        "map-range-0",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--max-range", "0", "--out", OUT],
        "--max-range",
    ),
    (
        "map-weights",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--weights", "heavy", "--out", OUT],
        "--weights",
    ),
    # trials
    ("trials-methods", ["trials", *SC, "--methods", "teleport", "--out", OUT], "--methods"),
    ("trials-no-model", ["trials", *SC, "--methods", "offline", "--out", OUT], "--model"),
    ("trials-model-truncated", ["trials", *SC, "--model", "{d}/truncated.pt", "--out", OUT], "--model"),
    ("trials-model-text", ["trials", *SC, "--model", "{d}/text.pt", "--methods", "clp", "--out", OUT], "--model"),
    ("trials-trials-0", ["trials", *SC, "--methods", "oracle", "--trials", "0", "--out", OUT], "--trials"),
    ("trials-trials-neg", ["trials", *SC, "--methods", "oracle", "--trials", "-3", "--out", OUT], "--trials"),
    ("trials-workers-0", ["trials", *SC, "--methods", "oracle", "--workers", "0", "--out", OUT], "--workers"),
    ("trials-max-time-neg", ["trials", *SC, "--methods", "oracle", "--max-time", "-1", "--out", OUT], "--max-time"),
    ("trials-max-time-nan", ["trials", *SC, "--methods", "oracle", "--max-time", "nan", "--out", OUT], "--max-time"),
    (
        "trials-jitter-neg",
        ["trials", *SC, "--methods", "oracle", "--start-jitter", "-1", "0", "--out", OUT],
        "--start-jitter",
    ),
    (
        "trials-jitter-nan",
        ["trials", *SC, "--methods", "oracle", "--start-jitter", "nan", "0", "--out", OUT],
        "--start-jitter",
    ),
    ("trials-lethal-big", ["trials", *SC, "--methods", "oracle", "--lethal-tau", "1.5", "--out", OUT], "--lethal-tau"),
    ("trials-lethal-neg", ["trials", *SC, "--methods", "oracle", "--lethal-tau", "-0.1", "--out", OUT], "--lethal-tau"),
    ("trials-weights", ["trials", *SC, "--methods", "oracle", "--weights", "1,2", "--out", OUT], "--weights"),
    ("trials-backend", ["trials", *SC, "--backend", "mpi", "--out", OUT], "--backend"),
    ("trials-seed-neg", ["trials", *SC, "--methods", "oracle", "--seed", "-5", "--out", OUT], "--seed"),
    # train
    ("train-data-missing", ["train", "--data", "{d}/none", "--out", OUT], "--data"),
    ("train-data-file", ["train", "--data", "{d}/a_file", "--out", OUT], "--data"),
    ("train-data-empty", ["train", "--data", "{d}/empty", "--out", OUT], "--data"),
    ("train-inf-row", ["train", "--data", "{d}/inf", "--out", OUT], "row 3"),
    ("train-nan-row", ["train", "--data", "{d}/nan", "--out", OUT], "row 3"),
    ("train-truncated-shard", ["train", "--data", "{d}/trunc", "--out", OUT], "shard_000000.npz"),
    ("train-epochs-0", ["train", "--data", "{d}/good", "--max-epochs", "0", "--out", OUT], "--max-epochs"),
    ("train-epochs-neg", ["train", "--data", "{d}/good", "--max-epochs", "-5", "--out", OUT], "--max-epochs"),
    ("train-threads-neg", ["train", "--data", "{d}/good", "--threads", "-2", "--out", OUT], "--threads"),
    ("train-threads-0", ["train", "--data", "{d}/good", "--threads", "0", "--out", OUT], "--threads"),
    ("train-config-missing", ["train", "--data", "{d}/good", "--config", "{d}/none.yaml", "--out", OUT], "--config"),
    (
        "train-config-malformed",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_malformed.yaml", "--out", OUT],
        "--config",
    ),
    ("train-config-list", ["train", "--data", "{d}/good", "--config", "{d}/cfg_list.yaml", "--out", OUT], "--config"),
    (
        "train-config-not-utf8",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_notutf8.yaml", "--out", OUT],
        "--config",
    ),
    (
        "train-config-unknown",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_unknown.yaml", "--out", OUT],
        "--config",
    ),
    (
        "train-config-bad-value",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_epochs.yaml", "--out", OUT],
        "--config",
    ),
    # walk
    (
        "walk-duration-nan",
        ["walk", "--friction", "1", "--duration", "nan", "--cmd", "0,0,0", "--out", OUT],
        "--duration",
    ),
    (
        "walk-duration-inf",
        ["walk", "--friction", "1", "--duration", "inf", "--cmd", "0,0,0", "--out", OUT],
        "--duration",
    ),
    (
        "walk-duration-neg",
        ["walk", "--friction", "1", "--duration", "-1", "--cmd", "0,0,0", "--out", OUT],
        "--duration",
    ),
    (
        "walk-settle-neg",
        ["walk", "--friction", "1", "--duration", "1", "--settle", "-1", "--cmd", "0,0,0", "--out", OUT],
        "--settle",
    ),
    ("walk-friction-0", ["walk", "--friction", "0", "--duration", "1", "--cmd", "0,0,0", "--out", OUT], "--friction"),
    (
        "walk-friction-1e9",
        ["walk", "--friction", "1e9", "--duration", "1", "--cmd", "0,0,0", "--out", OUT],
        "--friction",
    ),
    (
        "walk-friction-nan",
        ["walk", "--friction", "nan", "--duration", "1", "--cmd", "0,0,0", "--out", OUT],
        "--friction",
    ),
    ("walk-cmd-two", ["walk", "--friction", "1", "--duration", "1", "--cmd", "0.4,0", "--out", OUT], "--cmd"),
    ("walk-cmd-nan", ["walk", "--friction", "1", "--duration", "1", "--cmd", "nan,0,0", "--out", OUT], "--cmd"),
    (
        "walk-start-off-world",
        ["walk", *SC, "--duration", "1", "--cmd", "0,0,0", "--start", "99,99,0", "--out", OUT],
        "--start",
    ),
    (
        "walk-start-footprint",
        ["walk", *SC, "--duration", "1", "--cmd", "0,0,0", "--start", "0.2,3,0", "--out", OUT],
        "--start",
    ),
    ("walk-start-two", ["walk", *SC, "--duration", "1", "--cmd", "0,0,0", "--start", "1,2", "--out", OUT], "--start"),
    (
        "walk-start-off-plane",
        ["walk", "--friction", "1", "--duration", "1", "--cmd", "0,0,0", "--start", "99,0,0", "--out", OUT],
        "--start",
    ),
    (
        "walk-dt-neg",
        ["walk", "--friction", "1", "--duration", "1", "--cmd", "0,0,0", "--dt", "-1", "--out", OUT],
        "--dt",
    ),
    (
        "walk-seed-neg",
        ["walk", "--friction", "1", "--duration", "1", "--random-commands", "--seed", "-1", "--out", OUT],
        "--seed",
    ),
    # plan
    ("plan-both-sources", ["plan", *SC, "--oracle", "--costmap", "{d}/nokeys.npz", "--out", OUT], "--costmap"),
    ("plan-no-source", ["plan", *SC, "--out", OUT], "--oracle"),
    (
        "plan-costmap-missing",
        ["plan", "--costmap", "{d}/none.npz", "--start", "1,1,0", "--goal", "2,2,0", "--out", OUT],
        "--costmap",
    ),
    (
        "plan-costmap-text",
        ["plan", "--costmap", "{d}/a_file", "--start", "1,1,0", "--goal", "2,2,0", "--out", OUT],
        "--costmap",
    ),
    (
        "plan-costmap-keys",
        ["plan", "--costmap", "{d}/nokeys.npz", "--start", "1,1,0", "--goal", "2,2,0", "--out", OUT],
        "--costmap",
    ),
    (
        "plan-primitives-missing",
        ["plan", *SC, "--oracle", "--primitives", "{d}/none.json", "--out", OUT],
        "--primitives",
    ),
    ("plan-primitives-bad", ["plan", *SC, "--oracle", "--primitives", "{d}/prims.json", "--out", OUT], "--primitives"),
    ("plan-resolution-0", ["plan", *SC, "--oracle", "--resolution", "0", "--out", OUT], "--resolution"),
    ("plan-resolution-nan", ["plan", *SC, "--oracle", "--resolution", "nan", "--out", OUT], "--resolution"),
    ("plan-radius-neg", ["plan", *SC, "--oracle", "--turning-radius", "-1", "--out", OUT], "--turning-radius"),
    ("plan-time-0", ["plan", *SC, "--oracle", "--time-limit", "0", "--out", OUT], "--time-limit"),
    ("plan-unfav-2", ["plan", *SC, "--oracle", "--unfavorable-tau", "2", "--out", OUT], "--unfavorable-tau"),
    ("plan-inflation-neg", ["plan", *SC, "--oracle", "--cost-inflation", "-1", "--out", OUT], "--cost-inflation"),
    ("plan-headings", ["plan", *SC, "--oracle", "--headings", "5", "--out", OUT], "--headings"),
    (
        "plan-config-malformed",
        ["plan", *SC, "--oracle", "--config", "{d}/cfg_malformed.yaml", "--out", OUT],
        "--config",
    ),
    (
        "plan-config-section-list",
        ["plan", *SC, "--oracle", "--config", "{d}/cfg_costmap_list.yaml", "--out", OUT],
        "--config",
    ),
    ("plan-start-two", ["plan", *SC, "--oracle", "--start", "1,2", "--out", OUT], "--start"),
    # rl
    # campaign
    ("campaign-trials-0", ["campaign", *SC, "--methods", "oracle", "--trials", "0", "--out", OUT], "--trials"),
    ("campaign-seeds-3-1", ["campaign", *SC, "--methods", "oracle", "--seeds", "3-1", "--out", OUT], "--seeds '3-1'"),
    ("campaign-seeds-text", ["campaign", *SC, "--methods", "oracle", "--seeds", "a-b", "--out", OUT], "--seeds"),
    (
        "campaign-retention-missing",
        ["campaign", *SC, "--methods", "oracle", "--retention-scenario", "atlantis", "--out", OUT],
        "--retention-scenario 'atlantis'",
    ),
    ("campaign-no-model", ["campaign", *SC, "--methods", "clp", "--out", OUT], "--model"),
    (
        "campaign-resume-other",
        ["campaign", *SC, "--methods", "oracle", "--resume", "--out", "{d}/other_campaign"],
        "--resume",
    ),
    ("campaign-resume-empty", ["campaign", *SC, "--methods", "oracle", "--resume", "--out", "{d}/empty"], "--resume"),
    ("rl-steps-0", ["rl", "--steps", "0", "--out", OUT], "--steps"),
    ("rl-steps-neg", ["rl", "--steps", "-1", "--out", OUT], "--steps"),
    ("rl-n-steps-1", ["rl", "--steps", "10", "--n-steps", "1", "--out", OUT], "--n-steps"),
    ("rl-batch-1", ["rl", "--steps", "10", "--batch-size", "1", "--out", OUT], "--batch-size"),
    ("rl-epochs-0", ["rl", "--steps", "10", "--epochs", "0", "--out", OUT], "--epochs"),
    ("rl-noise-neg", ["rl", "--steps", "10", "--start-noise", "-1", "--out", OUT], "--start-noise"),
    ("rl-episode-0", ["rl", "--steps", "10", "--max-episode-s", "0", "--out", OUT], "--max-episode-s"),
    ("rl-episode-nan", ["rl", "--steps", "10", "--max-episode-s", "nan", "--out", OUT], "--max-episode-s"),
    ("rl-map-no-model", ["rl", "--steps", "10", "--env", "Go2TerrainMap-v0", "--out", OUT], "--model"),
    (
        "rl-model-truncated",
        ["rl", "--steps", "10", "--env", "Go2TerrainMap-v0", "--model", "{d}/truncated.pt", "--out", OUT],
        "--model",
    ),
    ("rl-env", ["rl", "--steps", "10", "--env", "CartPole-v1", "--out", OUT], "--env"),
    # world, bench
    ("world-view-0", ["world", *SC, "--view-size", "0", "10", "--out", OUT], "--view-size"),
    ("world-view-huge", ["world", *SC, "--view-size", "100000", "10", "--out", OUT], "--view-size"),
    ("bench-component", ["bench", "warp", "--out", "{out}.json"], "component"),
    ("bench-repeats-0", ["bench", "world", "--repeats", "0", "--out", "{out}.json"], "--repeats"),
    # stream
    ("stream-seeds-text", ["stream", "--synthetic", "--seeds", "a-b", "--out", OUT], "--seeds"),
    ("stream-seeds-empty", ["stream", "--synthetic", "--seeds", ",", "--out", OUT], "--seeds"),
    ("stream-anchor-0", ["stream", "--synthetic", "--anchor-fraction", "0", "--out", OUT], "--anchor-fraction"),
    ("stream-anchor-big", ["stream", "--synthetic", "--anchor-fraction", "1.5", "--out", OUT], "--anchor-fraction"),
    ("stream-orders-0", ["stream", "--synthetic", "--stream-orders", "0", "--out", OUT], "--stream-orders"),
    ("stream-data-missing", ["stream", "--data", "{d}/none", "--out", OUT], "--data"),
    ("stream-recording-missing", ["stream", "--recording", "{d}/none", "--out", OUT], "--recording"),
    ("stream-two-sources", ["stream", "--data", "{d}/good", "--synthetic", "--out", OUT], "--synthetic"),
    (
        "stream-config-malformed",
        ["stream", "--synthetic", "--config", "{d}/cfg_malformed.yaml", "--out", OUT],
        "--config",
    ),
    ("stream-scenario", ["stream", "--scenario", "nowhere", "--synthetic", "--out", OUT], "scenario 'nowhere'"),
    # reproduce
    ("reproduce-workers-0", ["reproduce", "--quick", "--workers", "0", "--out", OUT], "--workers"),
    ("reproduce-seed-neg", ["reproduce", "--quick", "--seed", "-1", "--out", OUT], "--seed"),
]


def _listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("case_id, argv, needle", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_in_one_line(case_id, argv, needle, files, tmp_path, capsys):
    out = tmp_path / "out"
    d = Path(files["d"])
    before = _listing(d)
    args = [a.format(out=out, **files) for a in argv]
    rc = main(args)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert needle in lines[0], lines[0]
    assert not out.exists() and not Path(f"{out}.json").exists()  # nothing written
    assert _listing(d) == before  # inputs and existing folders untouched


def test_the_table_is_big_enough():
    assert len(CASES) >= 90 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["world", "--scenario", "quick", "--out"], "--out"),
        (["trials", "--max-time", "nan", "--methods", "oracle", "--out", "x"], "--max-time"),
        # walk imports the simulator with its module: pybullet's import banner must not add a line
        (["walk", "--duration", "nan", "--cmd", "0.5,0,0", "--out", "x"], "--duration"),
    ],
)
def test_a_real_process_prints_one_line_and_exits_2(tmp_path, argv, needle):
    proc = subprocess.run(
        [sys.executable, "-m", "scripts.cli", *argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "x").exists()
