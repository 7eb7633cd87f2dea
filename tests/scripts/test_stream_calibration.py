"""Stream study (Sec. IV-C): the candidate lr calibration sees only the floor's fit and selection
splits, a null candidate at the calibrated lr keeps the anchor, and the recorded quick stream of
`make demo` promotes CL-P candidates. Fixtures ``sets`` and ``data_dir``: tests/scripts/conftest.py."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from scripts.cli import main
from scripts.experiments.stream_study import StreamStudyConfig
from scripts.stream import load_stream_data
from tests.scripts.stream_data import SYNTHETIC_GRID, nosens_config, stream_on_data

torch.set_num_threads(1)


def test_calibration_sees_only_the_floor_fit_and_selection_split(data_dir, sets, tmp_path, monkeypatch):
    import traversability.continual.lr_calibration as cal

    seen = []
    real = cal.calibrated_config

    def spy(model, fit_set, selection_set, config, lr=None):
        seen.append((fit_set, selection_set))
        return real(model, fit_set, selection_set, config, lr)

    monkeypatch.setattr(cal, "calibrated_config", spy)
    assert stream_on_data(data_dir, tmp_path / "c", "--methods", "clp") == 0
    ((fit, sel),) = seen
    rows = lambda s: {x.tobytes() for x in np.asarray(s.X)}
    assert len(fit) + len(sel) == len(sets["initial"]) and rows(fit) | rows(sel) == rows(sets["initial"])
    assert not rows(fit) & rows(sel)
    for other in [sets["anchor"], sets["stream"], *sets["tests"].values()]:
        assert not (rows(fit) | rows(sel)) & rows(other)


def test_null_candidate_at_the_calibrated_lr_keeps_the_anchor(sets):
    from dataclasses import replace

    from scripts.experiments.stream_study import initial_split, train_initial_model
    from traversability.continual.config import ContinualConfig
    from traversability.continual.lr_calibration import calibrate_lr, null_candidate_changes

    cfg = StreamStudyConfig(seeds=(42,))
    model = train_initial_model(sets["initial"], cfg)
    tr, va = initial_split(sets["initial"], cfg)
    cc = ContinualConfig(lr_grid=tuple(SYNTHETIC_GRID))
    calib = calibrate_lr(model, sets["initial"][tr], sets["initial"][va], cc)
    assert calib.chosen_lr is not None
    changes = null_candidate_changes(
        model, sets["initial"][tr], sets["anchor"], replace(cc, calibration_k=5), calib.chosen_lr
    )
    assert len(changes) == 5 and np.median(changes) <= cc.rho_max
    # a larger lr moves the anchor by more than rho_max: the calibration is not vacuous
    assert np.median(null_candidate_changes(model, sets["initial"][tr], sets["anchor"], cc, 1e-3)) > cc.rho_max


@pytest.mark.slow
def test_quick_recorded_stream_promotes_clp_candidates(tmp_path):
    """`make demo`'s stream step (reproduce --quick): recorded in the `stream` world, seeds 42-43."""
    out = tmp_path / "quick"
    assert (
        main(
            ["stream", "--scenario", "stream", "--seeds", "42-43", "--stream-orders", "1", "--quick", "--out", str(out)]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_anchor"] >= 300
    assert summary["calibration"]["chosen_lr"] is not None
    assert summary["methods"]["clp"]["promoted"] >= 1


@pytest.mark.slow
def test_null_candidate_keeps_the_recorded_quick_anchor(tmp_path):
    """At the calibrated lr a null candidate moves the recorded anchor by <= rho_max (median of 5 seeds)."""
    out = tmp_path / "quick"
    assert (
        main(
            [
                "stream",
                "--scenario",
                "stream",
                "--seeds",
                "42",
                "--methods",
                "clp",
                "--quick",
                "--out",
                str(out),
                "--config",
                str(nosens_config(tmp_path)),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    from scripts.experiments.stream_study import initial_split, train_initial_model
    from traversability.continual.config import ContinualConfig
    from traversability.continual.lr_calibration import null_candidate_changes

    initial, anchor, _stream, _tests = load_stream_data(out / "data")
    cfg = StreamStudyConfig()
    model = train_initial_model(initial, cfg)
    fit, _sel = initial_split(initial, cfg)
    changes = null_candidate_changes(
        model, initial[fit], anchor, ContinualConfig(), summary["calibration"]["chosen_lr"]
    )
    assert len(changes) == 5 and np.median(changes) <= 0.0015
