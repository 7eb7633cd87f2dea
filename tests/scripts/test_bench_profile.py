"""The profile tables of docs/performance.md: self time and inclusive shares of a py-spy raw file."""

from scripts.bench_profile import inclusive, main, self_time

RAW = """main (a.py:1);drive (r.py:5);tick (s.py:9);step (p.py:3) 6
main (a.py:1);drive (r.py:5);tick (s.py:10) 2
main (a.py:1);drive (r.py:5);on_frame (q.py:2);backbone (f.py:7) 4
main (a.py:1);build (w.py:4) 8
"""


def test_self_time_and_inclusive_shares_count_only_stacks_under_the_frame(tmp_path, capsys):
    f = tmp_path / "raw.txt"
    f.write_text(RAW)
    total, counts = self_time(f, "drive (")
    assert total == 12 and counts == {"step (p.py)": 6, "tick (s.py)": 2, "backbone (f.py)": 4}
    total, parts = inclusive(f, "drive (", ["tick (", "on_frame", "build ("])
    assert total == 12 and parts == {"tick (": 8, "on_frame": 4}
    assert main([str(f), "--under", "drive (", "--parts", "tick (", "on_frame"]) == 0
    out = capsys.readouterr().out
    assert "| 50.0 % | `step (p.py)` |" in out and "| 66.7 % | `tick (` |" in out and "| 33.3 % | `on_frame` |" in out
