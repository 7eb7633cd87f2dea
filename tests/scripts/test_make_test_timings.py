"""The timed clean-clone ``make test`` runs of docs/performance.md (issue 22: no longer than 4 min
16 s): each round's table and sentences are its committed ``timed_ci.sh`` logs, not figures typed in."""

from __future__ import annotations

import json
import re

from tests.scripts.test_readme_speed_table import BENCH, _prose


def _ci_log(name: str, round_dir: str = "nineteenth_round") -> dict[str, float]:
    """One timed clean-clone ``make test`` (``timed_ci.sh``): set-up, pytest, total, steal (s), tests passed and skipped."""
    text = (BENCH / round_dir / f"ci_{name}.txt").read_text(encoding="utf-8")
    total, steal_ticks = re.search(r"^total ([0-9.]+) steal_ticks (\d+)$", text, re.M).groups()
    passed, skipped, pytest_s = re.search(
        r"^ *[0-9.]+ (\d+) passed(?:, (\d+) skipped)?(?:, \d+ deselected)? in ([0-9.]+)s", text, re.M
    ).groups()
    return {
        "set-up": float(re.search(r"^ *([0-9.]+) touch \.venv/\.test", text, re.M).group(1)),
        "pytest": float(pytest_s),
        "total": float(total),
        "steal": int(steal_ticks) / 100,  # /proc/stat counts in USER_HZ, 100 per second
        "passed": int(passed),
        "skipped": int(skipped or 0),
    }


def test_the_nineteenth_rounds_table_and_prose_are_its_logs():
    """Compiling on first import: the table is the six logs, the sentences under it their differences."""
    perf = _prose("docs/performance.md")
    pairs = [("main1", "lazy1"), ("main2", "lazy2"), ("lazy3", "main3")]
    logs = {name: _ci_log(name) for pair in pairs for name in pair}
    for k, pair in enumerate(pairs, 1):
        for name in pair:
            f = logs[name]
            cells = " | ".join(f"{f[c]:.1f} s" for c in ("set-up", "pytest", "total", "steal"))
            assert f"| {k} | `ci_{name}.txt` | {cells} |" in perf, name
    main_, lazy = ({k: logs[f"{kind}{k}"] for k in (1, 2, 3)} for kind in ("main", "lazy"))  # by pair
    shorter = [main_[k]["set-up"] - lazy[k]["set-up"] for k in (1, 2, 3)]
    assert f"set-up is {min(shorter):.0f}-{max(shorter):.0f} s shorter" in perf
    longer = [lazy[k]["pytest"] - main_[k]["pytest"] for k in (2, 3)]  # the two pairs with similar steal
    assert all(abs(lazy[k]["steal"] - main_[k]["steal"]) < 3.0 for k in (2, 3))
    assert f"pytest {min(longer):.0f}-{max(longer):.0f} s longer in the two pairs with similar steal" in perf
    saved = {k: main_[k]["total"] - lazy[k]["total"] for k in (1, 2, 3)}
    assert saved[2] > 0 > saved[3]
    assert f"saved {saved[2]:.1f} s in the second pair and lost {-saved[3]:.1f} s in the third" in perf
    more_steal = main_[1]["steal"] - lazy[1]["steal"]
    assert f"first pair's {saved[1]:.0f} s comes with {more_steal:.0f} s more steal on main's side" in perf
    counts = json.loads((BENCH / "nineteenth_round" / "pyc_counts.json").read_text(encoding="utf-8"))
    assert (
        f"{counts['main']['pyc_files']} `.pyc` files for {counts['main']['py_files']} `.py` files; "
        f"the variant's {counts['lazy']['pyc_files']}"
    ) in perf
    totals = sorted(f["total"] for f in logs.values())
    assert totals[0] > 4 * 60 + 16  # every run above the bound

    def min_s(t: float) -> str:
        return f"{int(round(t)) // 60} min {int(round(t)) % 60} s"

    assert f"issue 22's 4 min 16 s, main's included ({min_s(totals[0])} to {min_s(totals[-1])})" in perf


def test_the_twentieth_rounds_table_and_prose_are_its_logs():
    """``make test`` beside the code of issue 22's day: the table is the eight logs, the sentences under it theirs."""
    perf = _prose("docs/performance.md")
    pairs = [("main1", "old1"), ("old2", "main2"), ("main3", "old3"), ("old4", "main4")]
    logs = {name: _ci_log(name, "twentieth_round") for pair in pairs for name in pair}
    for k, pair in enumerate(pairs, 1):
        for name in pair:
            f = logs[name]
            code = "main bdab7a7" if name.startswith("main") else "7ff9a3b"
            tests = f"{f['passed']}" + (f" (+{f['skipped']} skipped)" if f["skipped"] else "")
            times = [f"{f[c]:.1f} s" for c in ("set-up", "pytest", "total", "steal")]
            row = " | ".join([str(k), f"`ci_{name}.txt`", code, *times[:2], tests, *times[2:]])
            assert f"| {row} |" in perf, name
    main_, old = ([logs[f"{kind}{k}"] for k in (1, 2, 3, 4)] for kind in ("main", "old"))  # by pair

    def span(runs, key):
        values = sorted(r[key] for r in runs)
        return f"{values[0]:.1f}-{values[-1]:.1f} s"

    gains = [o["total"] - m["total"] for m, o in zip(main_, old)]
    assert min(gains) > 0
    setup = _prose("docs/setup.md")  # the README's set-up timings, moved there
    assert '`make test` was shorter in each of four pairs (docs/performance.md, "Twentieth round")' in setup
    assert "the code issue 22's first profiles were taken at (7ff9a3b)" in setup
    assert "7ff9a3b, main when the issue's first profiles were taken" in perf
    assert "## Top-10 self time, before the changes (today's main, 7ff9a3b) " in perf  # that section's heading
    assert (
        "was shorter in each pair, by " + ", ".join(f"{g:.1f}" for g in gains[:-1]) + f" and {gains[-1]:.1f} s" in perf
    )
    assert f"took {span(main_, 'set-up')} against pip's {span(old, 'set-up')}" in perf
    (main_tests,), (old_tests,) = ({r["passed"] for r in runs} for runs in (main_, old))
    assert f"ran {main_tests} tests in {span(main_, 'pytest')} over the two cores" in perf
    assert f"against the old code's {old_tests} in {span(old, 'pytest')} in one process" in perf
    bound = 4 * 60 + 16
    under, over = [r for r in main_ if r["total"] <= bound], [r for r in main_ if r["total"] > bound]
    assert (len(under), len(over)) == (3, 1)
    assert (
        f"Three of main's four runs are under 4 min 16 s ({span(under, 'total')}; the fourth {over[0]['total']:.1f} s)"
        in perf
    )
    old_under = sorted(r["total"] for r in old if r["total"] <= bound)
    assert f"and two of the old code's ({old_under[0]:.1f} and {old_under[1]:.1f} s)" in perf
    assert {r["skipped"] for r in old} == {10} and "The old code's ten Nav2 lattice-file tests skipped" in perf


def test_session26s_make_test_table_is_its_logs():
    """docs/performance.md, "Twenty-first round" (session 26): each row is its log's figures."""
    perf = _prose("docs/performance.md")
    for name, code in (
        ("a1fecc7_1", "a1fecc7"),
        ("a1fecc7_2", "a1fecc7"),
        ("9c0a72b", "9c0a72b"),
        ("b614657", "b614657"),
        ("e638380", "e638380"),
    ):
        f = _ci_log(name, "session26")
        row = (
            f"| `ci_{name}.txt` | {code} | {f['set-up']:.1f} s | {f['pytest']:.1f} s | {f['passed']} | "
            f"{f['total']:.1f} s | {f['steal']:.1f} s |"
        )
        assert row in perf, name
    bound = 4 * 60 + 16
    new = [_ci_log(n, "session26")["total"] for n in ("a1fecc7_1", "a1fecc7_2", "9c0a72b", "e638380")]
    old = _ci_log("b614657", "session26")["total"]
    assert sum(t > bound for t in new) == 2 and old < bound and new[-1] < old
    assert "Two of the four runs of this session's code are above 4 min 16 s, and two below" in perf
