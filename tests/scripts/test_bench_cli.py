"""`go2trav bench closed_loop` runs one learned closed-loop trial beside bare stepping (issue 22)."""

import json

from scripts.cli import main


def test_bench_closed_loop_quick_measures_the_loop_beside_its_ceiling(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "closed_loop", "--quick", "--out", str(out)]) == 0
    r = json.loads(out.read_text())["components"]["closed_loop"]
    (loop,) = r["loops"]
    assert loop["sim_s"] > 5.0 and loop["replans"] >= 1
    assert r["closed_loop_rtf_median"] > 0 and r["bare_step_rtf_median"] > r["closed_loop_rtf_median"]
    assert 0 < r["closed_loop_vs_bare"] < 1
