"""Refit candidates in the stream study (README "Refit candidates in the stream study")."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

import traversability.continual.learner as learner_mod
from scripts.cli import main
from scripts.experiments.stream_report import candidate_kind_section
from scripts.experiments.stream_study import StreamStudyConfig, initial_split, run_stream_study
from scripts.experiments.synthetic_stream import make_study_sets
from tests.scripts.stream_data import write_shards
from traversability.continual.config import ContinualConfig
from traversability.learning.training import TrainConfig

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def sets():
    return make_study_sets(seed=2, n_initial=240, n_anchor=300, n_stream=(90, 90, 90), n_test=50)


def _rows(X: np.ndarray) -> set[bytes]:
    return {r.tobytes() for r in np.ascontiguousarray(X, dtype=np.float32)}


def test_refit_needs_the_initial_splits():
    with pytest.raises(ValueError, match="replay_initial"):
        StreamStudyConfig(continual=ContinualConfig(refit_every=3))
    StreamStudyConfig(continual=ContinualConfig(refit_every=3), replay_initial=True)


def test_refits_train_on_the_floor_fit_split_and_stop_on_its_selection_split(sets, monkeypatch):
    seen = []
    real = learner_mod.refit_candidate

    def spy(deployed, train_set, selection_set, seed, lambda_e=0.01):
        seen.append((train_set[0].copy(), selection_set[0].copy()))
        return real(deployed, train_set, selection_set, seed, lambda_e)

    monkeypatch.setattr(learner_mod, "refit_candidate", spy)
    cfg = StreamStudyConfig(
        seeds=(42,),
        init_train=TrainConfig(max_epochs=30, patience=8),
        continual=ContinualConfig(refit_every=2),
        replay_initial=True,
    )
    res = run_stream_study(sets["initial"], sets["anchor"], sets["stream"], sets["tests"], cfg)
    runs = {r["method"]: r for r in res["runs"]}
    fit_idx, sel_idx = initial_split(sets["initial"], cfg)
    fit_rows, sel_rows = _rows(sets["initial"].X[fit_idx]), _rows(sets["initial"].X[sel_idx])
    held_out = _rows(sets["anchor"].X) | set().union(*(_rows(t.X) for t in sets["tests"].values()))
    n_refits = sum(r["by_candidate"].get("refit", {}).get("opportunities", 0) for r in runs.values())
    assert n_refits == len(seen) > 0
    for train_X, sel_X in seen:
        assert _rows(sel_X) == sel_rows  # early stopping on the floor model-selection split
        assert fit_rows <= _rows(train_X)  # the floor fit split is in every refit's data
        assert not (_rows(train_X) & (held_out | sel_rows))  # never the anchor, the tests or the selection split
    for m, r in runs.items():
        kinds = [e["candidate"] for e in r["events"]]
        if m == "naive":  # naive replays nothing and never refits
            assert set(kinds) == {"steps"}
        else:
            assert kinds == ["refit" if (k + 1) % 2 == 0 else "steps" for k in range(len(kinds))]
        assert sum(c["opportunities"] for c in r["by_candidate"].values()) == r["opportunities"]
        assert sum(c["promoted"] for c in r["by_candidate"].values()) == r["promoted"]
    assert (
        res["summary"]["clp"]["by_candidate"]["refit"]["opportunities"]
        == runs["clp"]["by_candidate"]["refit"]["opportunities"]
    )
    assert "by_candidate" not in res["summary"]["naive"]  # steps only: no split
    lines = candidate_kind_section(res["summary"])
    assert any(line.startswith("| CL-P | refit |") for line in lines)


def test_stream_command_with_refits(sets, tmp_path, capsys):
    data = tmp_path / "data"
    for name, parts in (
        ("initial", [sets["initial"]]),
        ("anchor", [sets["anchor"]]),
        ("stream", [sets["stream"]]),
        ("test", list(sets["tests"].values())),
    ):
        write_shards(data / name, parts)
    base = ["stream", "--scenario", "stream", "--data", str(data), "--seeds", "42", "--quick", "--methods", "clp"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("continual: {refit_every: 3}\nsensitivity_lrs: []\n")
    assert main(base + ["--config", str(bad), "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "refit_every 3" in err[0] and "replay_initial" in err[0]
    assert not (tmp_path / "never").exists()
    good = tmp_path / "good.yaml"
    good.write_text("replay_initial: true\ncontinual: {refit_every: 2}\nsensitivity_lrs: []\noptimizer_table: false\n")
    out = tmp_path / "run"
    assert main(base + ["--config", str(good), "--lr", "1e-7", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    kinds = summary["all_orders"]["methods"]["clp"]["by_candidate"]
    assert set(kinds) == {"steps", "refit"} and kinds["refit"]["opportunities"] >= 1
    assert summary["config"]["replay_initial"] is True and summary["config"]["continual"]["refit_every"] == 2
    assert "## Candidates by kind" in (out / "report.md").read_text()
