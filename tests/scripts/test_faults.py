"""One test per fault of issue 19: corrupt model, inf / NaN descriptor, truncated shard, a model
validation never selected, ``collect --append`` after a kill, a crashed trial, umask, --overwrite.
(kill -9 between the learner's two renames: tests/traversability/test_continual_checkpoints.py.)"""

from __future__ import annotations

import argparse
import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from scripts import argcheck
from scripts.cli import main
from tests.scripts.test_train_cli import _write_shards
from traversability.learning.dataset import ShardWriter, load_samples


def _poison(folder: Path, value: float, shard: int = 0, row: int = 5) -> Path:
    p = sorted(folder.glob("shard_*.npz"))[shard]
    z = dict(np.load(p))
    z["X"][row, 0] = value
    np.savez(p, **z)
    return p


@pytest.mark.parametrize("value", [np.inf, np.nan])
def test_non_finite_descriptor_refused_by_shard_and_row_or_dropped_with_a_count(tmp_path, capsys, value):
    data = tmp_path / "data"
    _write_shards(data, n=400)
    bad = _poison(data, value, shard=2, row=5)
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "a"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"shard {bad} row 5" in err and "--drop-nonfinite" in err
    assert not (tmp_path / "a").exists()
    assert (
        main(
            [
                "train",
                "--data",
                str(data),
                "--out",
                str(tmp_path / "b"),
                "--max-epochs",
                "3",
                "--no-progress",
                "--drop-nonfinite",
            ]
        )
        == 0
    )
    assert "skipped 1 non-finite rows of 400" in capsys.readouterr().out
    report = json.loads((tmp_path / "b" / "report.json").read_text())
    assert report["nonfinite_dropped"] == 1 and sum(report["split"].values()) == 399
    assert report["fit"]["best_epoch"] >= 0


def test_no_model_is_written_when_validation_selects_no_epoch(tmp_path, capsys, monkeypatch):
    import traversability.learning.training as training

    data = tmp_path / "data"
    _write_shards(data, n=200)

    def never_selects(*a, **k):  # what fit() raises when no epoch's validation NLL is finite
        raise training.FitError(
            "validation selected no epoch: the validation NLL was finite after none of the 2 epochs"
        )

    monkeypatch.setattr(training, "fit", never_selects)
    assert (
        main(["train", "--data", str(data), "--out", str(tmp_path / "run"), "--max-epochs", "2", "--no-progress"]) == 2
    )
    assert "validation selected no epoch" in capsys.readouterr().err
    assert not (tmp_path / "run" / "model.pt").exists()


def test_every_truncated_shard_is_named(tmp_path, capsys):
    data = tmp_path / "data"
    _write_shards(data, n=400)
    shards = sorted(data.glob("shard_*.npz"))
    for p in (shards[1], shards[4]):
        p.write_bytes(p.read_bytes()[: p.stat().st_size // 3])
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "2 of 7 shards unreadable" in err and str(shards[1]) in err and str(shards[4]) in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_corrupt_model_is_refused_before_any_trial(tmp_path, tiny_model_path, capsys):
    bad = tmp_path / "model.pt"
    bad.write_bytes(Path(tiny_model_path).read_bytes()[:-200])
    assert (
        main(
            [
                "trials",
                "--scenario",
                "quick",
                "--methods",
                "offline,oracle",
                "--model",
                str(bad),
                "--out",
                str(tmp_path / "run"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "--model" in err and str(bad) in err and err.count("\n") == 1
    assert not (tmp_path / "run").exists()


def test_a_crashed_trial_is_recorded_and_the_command_fails_unless_keep_going(tmp_path, capsys, monkeypatch):
    import scripts.closed_loop as closed_loop

    def crash(spec, learner=None):  # closed_loop._run(spec, learner)
        raise RuntimeError("simulated controller fault")

    monkeypatch.setattr(closed_loop, "_run", crash)
    argv = ["trials", "--scenario", "quick", "--methods", "oracle", "--trials", "2", "--no-progress"]
    assert main(argv + ["--out", str(tmp_path / "a")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2 trial(s) crashed" in err[0] and "RuntimeError: simulated controller fault" in err[0]
    rows = [json.loads(line) for line in (tmp_path / "a" / "trials.jsonl").read_text().splitlines()]
    assert [r["reason"] for r in rows] == ["error", "error"]
    assert main(argv + ["--keep-going", "--out", str(tmp_path / "b")]) == 0


def _fake_collect_shards(folder: Path, session: str, n: int) -> None:
    rng = np.random.default_rng(1)
    with ShardWriter(folder, shard_size=16) as w:
        for i in range(n):
            w.append(
                rng.normal(size=384),
                [0.01, 100, 0.3, 1.0, 500],
                np.ones(5),
                session,
                2.0 + 0.25 * (i // 4),
                i % 4,
                1.0,
                3.0,
                "floor",
            )


def test_append_after_a_kill_takes_a_new_session_id_and_summarises_the_folder(tmp_path, capsys):
    """A collect killed with -9 leaves complete shards and no summary.json; ``--append`` walks the
    same seeded route again, so with the old session id every new sample would collide."""
    out = tmp_path / "collect"
    _fake_collect_shards(out, "quick-collect-0", 48)
    assert (
        main(
            [
                "collect",
                "--scenario",
                "quick",
                "--minutes",
                "0.25",
                "--seed",
                "0",
                "--append",
                "--no-progress",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    s = load_samples(out)
    keys = list(zip(s.session_id.tolist(), np.round(s.stamp_s, 6).tolist(), s.foot.tolist()))
    assert len(set(keys)) == len(keys)  # no (session, stamp, foot) collision
    summary = json.loads((out / "summary.json").read_text())
    assert summary["session_id"] == "quick-collect-0-2"
    assert summary["samples"] == len(s) == 48 + summary["samples_this_session"]
    assert summary["samples_this_session"] > 0
    assert {e["session_id"]: e["samples"] for e in summary["sessions"]} == {
        "quick-collect-0": 48,
        "quick-collect-0-2": summary["samples_this_session"],
    }
    assert sum(summary["per_surface"].values()) == len(s)


def test_outputs_respect_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        assert main(["plan", "--scenario", "quick", "--oracle", "--out", str(tmp_path / "run")]) == 0
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in (tmp_path / "run").iterdir()}
    assert modes and set(modes.values()) == {0o644}, modes


def test_overwrite_moves_the_old_run_aside_and_stream_keeps_its_recording(tmp_path, capsys):
    out = tmp_path / "s"
    (out / "data").mkdir(parents=True)
    (out / "data" / "key.json").write_text("{}")
    (out / "summary.json").write_text("old")
    (out / "tau_offline.png").write_text("old figure")
    ns = argparse.Namespace(out=str(out), overwrite=True)
    prev = argcheck.prepare_out("stream", ns)
    assert sorted(p.name for p in out.iterdir()) == ["data"]
    assert sorted(p.name for p in prev.iterdir()) == ["summary.json", "tau_offline.png"]
    prev2 = argcheck.prepare_out("trials", argparse.Namespace(out=str(out), overwrite=True))
    assert not out.exists() and (prev2 / "data" / "key.json").is_file() and prev2 != prev


def test_an_interrupted_step_interrupts_the_whole_run(monkeypatch):
    """A step's Ctrl-C comes back from cli.main as exit status 130: reproduce and benchmark, which
    run their steps through it, stop there (KeyboardInterrupt, exit 130) instead of counting a
    failed step and going on with the next."""
    import scripts.cli as cli
    from scripts.reproduce import _step

    log: list[dict] = []
    monkeypatch.setattr(cli, "main", lambda argv: 1)
    assert _step("collect", ["collect"], log) is False and log[-1]["rc"] == 1  # a failure: the run goes on
    monkeypatch.setattr(cli, "main", lambda argv: 130)
    with pytest.raises(KeyboardInterrupt):
        _step("collect", ["collect"], log)


def test_a_model_without_its_train_folder_is_one_line(tmp_path, capsys, tiny_model_path):
    """The learned methods read the train folder beside model.pt (report.json, split.npz): a lone
    model.pt (copied out, or an interrupted train before train wrote it last) is refused in one line."""
    argv = ["trials", "--scenario", "quick", "--methods", "clp", "--trials", "1", "--model", str(tiny_model_path)]
    assert main([*argv, "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds no report.json" in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "t").exists()  # refused before any work
