"""A rerun of ``go2trav reproduce`` into an existing run folder: refused, or with ``--overwrite``
started clean with the old run kept beside it (the rule of every command, scripts.argcheck)."""

from __future__ import annotations

import pytest

from scripts import reproduce
from scripts.cli import main


@pytest.fixture
def steps(monkeypatch):
    """The names of the steps reproduce starts; each is stubbed to fail at once (rc 1)."""
    started = []

    def failing_step(name, argv, log):
        started.append(name)
        log.append({"step": name, "argv": argv, "rc": 1, "wall_s": 0.0})
        return False

    monkeypatch.setattr(reproduce, "_step", failing_step)
    return started


def test_a_rerun_moves_the_earlier_run_aside(tmp_path, steps, capsys):
    out = tmp_path / "run"
    (out / "collect").mkdir(parents=True)
    (out / "collect" / "shard_000000.npz").write_bytes(b"earlier contacts")

    assert main(["reproduce", "--quick", "--workers", "1", "--out", str(out)]) == 2  # refused: not empty
    assert "--overwrite" in capsys.readouterr().err and not steps
    assert main(["reproduce", "--quick", "--workers", "1", "--overwrite", "--out", str(out)]) == 1  # steps failed
    previous = [p for p in tmp_path.iterdir() if p.name.startswith("run.prev-")]
    assert len(previous) == 1
    assert (previous[0] / "collect" / "shard_000000.npz").read_bytes() == b"earlier contacts"
    assert not (out / "collect" / "shard_000000.npz").exists()
    assert steps and steps[0] == "collect"


def test_the_full_campaign_step_runs_the_readme_learning_config():
    """Full mode's campaign uses configs/campaign_refit.yaml (refits, multi-view samples); the file
    exists, loads as an experiment tree, and sets what the README says; quick keeps the defaults."""
    from scripts import config as xc
    from scripts.reproduce import CONFIGS_DIR, PLAN

    quick, full = PLAN["campaign_config"]
    assert quick is None
    exp = xc.build_experiment(xc.load_yaml(CONFIGS_DIR / full))
    assert exp.continual.refit_every == 3 and exp.trials.association_views == 8
    assert exp.continual.rho_max == 0.0015  # the gate itself is the paper's


def test_the_full_stream_steps_run_the_readme_refit_study():
    """Full mode's Table II uses configs/stream_refit.yaml: a StreamStudyConfig with refit
    candidates and the initial splits they need; quick keeps the paper's protocol."""
    from scripts.experiments.stream_study import StreamStudyConfig
    from scripts.reproduce import CONFIGS_DIR, PLAN

    quick, full = PLAN["stream_config"]
    assert quick is None
    cfg = StreamStudyConfig.from_dict(xc_yaml(CONFIGS_DIR / full))
    assert cfg.continual.refit_every == 3 and cfg.replay_initial
    assert cfg.continual.rho_max == 0.0015 and cfg.methods == ("clp", "replay", "naive")


def test_the_readme_table_ii_configs_differ_from_the_refit_study_in_one_setting_each():
    """README Table II's ablation: paper protocol -> + floor fit split replayed -> + refits. Each
    configs/ file adds one setting to the one before, and none runs the sensitivity table."""
    from dataclasses import asdict

    from scripts.experiments.stream_study import StreamStudyConfig
    from scripts.reproduce import CONFIGS_DIR

    paper, floor, refit = (
        StreamStudyConfig.from_dict(xc_yaml(CONFIGS_DIR / f"stream_{name}.yaml"))
        for name in ("paper", "floor_replay", "refit")
    )
    assert paper.sensitivity_lrs == floor.sensitivity_lrs == refit.sensitivity_lrs == ()
    assert asdict(paper) == asdict(StreamStudyConfig(sensitivity_lrs=()))
    assert asdict(floor) == asdict(StreamStudyConfig(sensitivity_lrs=(), replay_initial=True))
    assert asdict(refit) == {**asdict(floor), "continual": {**asdict(floor.continual), "refit_every": 3}}


def xc_yaml(path):
    from scripts import config as xc

    assert not xc.is_experiment_file(xc.load_yaml(path))  # the stream's own YAML, not an experiment tree
    return xc.load_yaml(path)


def test_a_runs_own_config_reruns_and_a_changed_tree_is_refused_by_its_key(tmp_path, steps, capsys):
    """reproduce follows its fixed plan: its own config.yaml (the default tree) reruns it; a
    --config that changes the tree is refused in one line naming the key, before any step."""
    first = tmp_path / "first"
    assert main(["reproduce", "--quick", "--workers", "1", "--out", str(first)]) == 1  # steps failed
    (first / "config.yaml").write_text("command: reproduce\nargs: {quick: true, workers: 1}\n")
    steps.clear()
    assert main(["reproduce", "--config", str(first / "config.yaml"), "--out", str(tmp_path / "again")]) == 1
    assert steps and steps[0] == "collect"  # accepted: the steps ran (and failed, as stubbed)
    steps.clear()
    capsys.readouterr()
    changed = tmp_path / "changed.yaml"
    changed.write_text("controller: {backend: compiled}\n")
    assert main(["reproduce", "--quick", "--config", str(changed), "--out", str(tmp_path / "no")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'controller.backend': reproduce runs its fixed plan" in err[0]
    assert not steps and not (tmp_path / "no").exists()
