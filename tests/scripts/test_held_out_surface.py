"""`python -m scripts.experiments.held_out_surface`: Table II on a surface held out of a train run."""

from __future__ import annotations

import json

from scripts.experiments import held_out_surface
from tests.scripts.test_learned_trials import tiny_run  # noqa: F401 (module-scoped tiny model: floor + ice)


def test_holding_out_ice_runs_every_method_and_writes_its_outputs(tiny_run, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "held"
    rc = held_out_surface.main(
        [
            "--train",
            str(tiny_run.parent),
            "--surface",
            "ice",
            "--methods",
            "clp,replay",
            "--seeds",
            "1",
            "--out",
            str(out),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["held_out_surface"] == "ice" and s["kept_surfaces"] == ["floor"]
    assert s["n"]["stream"] > 0 and s["n"]["anchor"] > 0
    assert set(s["summary"]) == {"clp", "replay"} and len(s["runs"]) == 2
    assert s["calibration"]["lr_used"] > 0
    # the stream holds only the held-out surface; the anchor and the initial fit never see it
    assert all(r["adapt_per_surface_pct"].keys() == {"ice"} for r in s["runs"])
    assert "Held-out surface `ice`" in (out / "report.md").read_text() and (out / "config.yaml").is_file()
    assert (out / "platform.json").is_file()


def test_an_unknown_surface_is_one_line_exit_2_and_writes_nothing(tiny_run, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "held"
    rc = held_out_surface.main(["--train", str(tiny_run.parent), "--surface", "grass", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--surface 'grass'" in err and len(err.splitlines()) == 1
    assert not out.exists()
    rc = held_out_surface.main(["--train", str(tmp_path), "--surface", "ice", "--out", str(out)])
    assert rc == 2 and "--train" in capsys.readouterr().err and not out.exists()
