"""The README's speed table (and each round's in docs/performance.md) is the one that
``scripts.bench_targets`` prints from the committed bench runs, not figures typed in by hand."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from scripts.bench_targets import main

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "docs" / "bench"


def _prose(doc: str) -> str:
    """A document's text with its line breaks and runs of spaces as single spaces (sentences span lines)."""
    return " ".join((ROOT / doc).read_text(encoding="utf-8").split())


def _printed(capsys, argv: list[str]) -> str:
    assert main(argv) == 0
    return capsys.readouterr().out


def _by_controller(capsys, runs: Path) -> str:
    files = [str(f) for kind in ("reference", "controller", "full") for f in sorted(runs.glob(f"speed_{kind}*.json"))]
    assert len(files) == 9
    table = _printed(capsys, ["--by-controller", *files])
    assert table.count("\n") == 20  # header, rule and the 18 rows (16 targets, 2 ratios)
    return table


@pytest.mark.parametrize(
    ("round_dir", "docs"),
    [
        ("fourteenth_round", ("README.md", "docs/performance.md")),
        ("thirteenth_round", ("docs/performance.md",)),
        ("tenth_round", ("docs/performance.md",)),
        ("ninth_round", ("docs/performance.md",)),
        ("eighth_round", ("docs/performance.md",)),
    ],
)
def test_the_speed_tables_are_printed_from_the_committed_runs(capsys, round_dir, docs):
    table = _by_controller(capsys, BENCH / round_dir)
    for doc in docs:
        assert table in (ROOT / doc).read_text(encoding="utf-8"), doc


@pytest.mark.parametrize("round_dir", ["thirteenth_round", "tenth_round", "ninth_round"])
def test_each_rounds_before_and_after_tables_are_printed_from_its_runs(capsys, round_dir):
    """The previous round's code and this round's, alternating, with both compiled paths."""
    runs = BENCH / round_dir
    perf = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    for pattern in ("speed_old_full*.json", "speed_full*.json"):
        files = sorted(str(f) for f in runs.glob(pattern))
        assert len(files) == 3
        assert _printed(capsys, files) in perf, pattern


def test_the_fourteenth_rounds_compiled_series_is_printed_from_its_runs(capsys):
    """Its three runs with both compiled paths, on their own (the by-controller table pools them with the rest)."""
    files = sorted(str(f) for f in (BENCH / "fourteenth_round").glob("speed_full*.json"))
    assert len(files) == 3
    assert _printed(capsys, files) in (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    "pattern",
    [
        "fourteenth_round/later_speed_full{k}.json",
        "fifteenth_round/speed_full{k}.json",
        "sixteenth_round/speed_full{k}.json",
        "sixteenth_round/speed_second{k}.json",
        "seventeenth_round/speed_full{k}.json",
        "seventeenth_round/speed_second{k}.json",
        "eighteenth_round/speed_full{k}.json",
        "eighteenth_round/speed_second{k}.json",
    ],
)
def test_the_later_series_and_its_machine_load_are_printed_from_its_runs(capsys, monkeypatch, pattern):
    """The fourteenth round's second series, the fifteenth's and the sixteenth's two, with the machine's load the
    bench recorded, as docs/performance.md quotes them (the paths as its command gives them, from
    the repository root)."""
    monkeypatch.chdir(ROOT)
    files = [f"docs/bench/{pattern.format(k=k)}" for k in (1, 2, 3)]
    table = _printed(capsys, files)
    assert "The machine while each run ran (`machine.load`):" in table
    assert table in (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")


def _fifteenth_closed_loop(name: str) -> dict:
    """The ``closed_loop`` component of ``docs/bench/fifteenth_round/NAME.json``."""
    run = json.loads((BENCH / "fifteenth_round" / f"{name}.json").read_text(encoding="utf-8"))
    return run["components"]["closed_loop"]


def test_the_fifteenth_rounds_single_closed_loop_runs_are_quoted_from_their_files():
    """docs/performance.md's table of the two single closed-loop runs holds each file's figures."""
    perf = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    for name in ("closed_loop1", "closed_loop2"):
        c = _fifteenth_closed_loop(name)
        load = c["machine_load"]
        row = next(line for line in perf.splitlines() if line.startswith(f"| `{name}.json` |"))
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert cells[2:] == [
            f"{c['closed_loop_rtf_median']}x",
            f"{c['closed_loop_rtf_cpu_median']}x",
            f"{c['bare_step_rtf_median']}x",
            f"{c['walk_rtf_median']}x",
            f"{load['steal_s']:g} s",
            f"{load['other_cores_busy']} cores",
        ], name
        for share in ("render_share_median", "frame_pipeline_share_median"):  # quoted in the text below it
            assert f"{100 * c[share]:.2f} %" in perf, (name, share)


def test_the_readme_quotes_the_fifteenth_rounds_closed_loop_figures_from_their_files():
    """The README's sentence on session 18's runs: the two single runs and the series' median and range."""
    one, two = _fifteenth_closed_loop("closed_loop1"), _fifteenth_closed_loop("closed_loop2")
    series = sorted(_fifteenth_closed_loop(f"speed_full{k}")["closed_loop_rtf_median"] for k in (1, 2, 3))
    readme = _prose("README.md")
    assert (
        f"gave {one['closed_loop_rtf_median']}x and {two['closed_loop_rtf_median']}x, with bare stepping in the "
        f"same runs at {one['bare_step_rtf_median']}x and {two['bare_step_rtf_median']}x, and a series of three "
        f"right after gave {series[1]}x ({series[0]}-{series[2]};"
    ) in readme


def test_the_readme_says_the_sixteenth_rounds_closed_loop_runs_are_below_6x():
    readme = _prose("README.md")
    assert "The sixteenth round's two series of the same code, in a slower state of the VM, are below 6x" in readme
    for series in ("speed_full", "speed_second"):
        for k in (1, 2, 3):
            run = json.loads((BENCH / "sixteenth_round" / f"{series}{k}.json").read_text(encoding="utf-8"))
            assert run["components"]["closed_loop"]["closed_loop_rtf_median"] < 6.0, (series, k)


def _bench_json(round_dir: str, name: str) -> dict:
    return json.loads((BENCH / round_dir / f"{name}.json").read_text(encoding="utf-8"))


def _bench_run(round_dir: str, name: str) -> dict:
    """A committed bench run's components, with its targets by measure under ``"targets"``."""
    run = _bench_json(round_dir, name)
    return run["components"] | {"targets": {t["measure"]: t for t in run["targets"]}}


def _series(round_dir: str, stem: str) -> list[dict]:
    return [_bench_run(round_dir, f"{stem}{k}") for k in (1, 2, 3)]


def _median(values: list[float]) -> float:
    return sorted(values)[len(values) // 2]


def _median_target(series: list[dict], measure: str) -> float:
    return _median([r["targets"][measure]["value"] for r in series])


def _quoted_range(runs: list[dict], key: str, scale: float = 1.0, unit: str = "") -> str:
    """``min-max`` of a closed-loop figure over ``runs``, as the prose quotes it (one decimal)."""
    values = [scale * r["closed_loop"][key] for r in runs]
    return f"{min(values):.1f}-{max(values):.1f}{unit}"


def test_the_seventeenth_rounds_prose_is_its_runs():
    """docs/performance.md's sentences under the seventeenth round's tables: what met, and the quoted ranges."""
    perf = _prose("docs/performance.md")
    first, second = (_series("seventeenth_round", stem) for stem in ("speed_full", "speed_second"))
    slow = _series("sixteenth_round", "speed_full") + _series("sixteenth_round", "speed_second")

    def loop(runs):
        return _median([r["closed_loop"]["closed_loop_rtf_median"] for r in runs])

    def walk(runs):
        return _median([r["walk"]["walk_command_rtf_median"] for r in runs])

    assert loop(first) >= 6.0 and walk(first) >= 10.0
    assert "In this series the closed loop's median meets 6x and the `walk` command's meets 10x" in perf
    for series in (slow[:3], slow[3:]):  # "stayed below both"
        assert loop(series) < 6.0 and walk(series) < 10.0
    assert walk(second) >= 10.0 and loop(second) < 6.0
    assert "In the second series the `walk` command meets 10x again, and the closed loop misses 6x" in perf
    readme = _prose("README.md")
    assert "on a fresh VM of the same kind, a first series meets 6x in its median and a second misses it" in readme

    runs = first + second
    assert f"ran at {_quoted_range(runs, 'bare_step_rtf_median', unit='x')} (" in perf
    assert f"rendering took {_quoted_range(runs, 'render_share_median', 100, ' %')} of the loop" in perf
    assert f"pipeline {_quoted_range(runs, 'frame_pipeline_share_median', 100, ' %')} (" in perf
    for series in (first, second):
        for measure in ("flat (`locomotion`)", "paper_sim (`locomotion`)"):  # "stays below 70 %, in its medians"
            name = f"controller-only walking / bare stepping, {measure}"
            assert _median_target(series, name) < 70.0, measure
    assert "the reference controller stays below 70 % of bare stepping in its medians" in perf


def test_the_performance_index_points_at_rounds_that_say_what_it_says():
    """docs/performance.md's index: each round it names is a section, and its verdicts are the committed series'."""
    perf = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    index, rest = perf.split("## Where to read what", 1)[1].split("\n## ", 1)
    headings = [line for line in ("\n## " + rest).splitlines() if line.startswith("## ")]
    rows = [line for line in index.splitlines() if line.startswith("| ") and line[2:5] not in ("iss", "---")]
    assert len(rows) == 8
    for row in rows:  # "Seventeenth, Fifteenth rounds", "Round 3", '"How `plan_ms` is measured"'
        for item in re.sub(r" \([^)]*\)", "", row.rstrip(" |").split(" | ")[-1]).split(", "):
            if item.startswith('"'):
                assert f"## {item.strip(chr(34))}\n" in perf, item
            else:
                name = item if item.startswith("Round") else item.split()[0] + " round"
                assert any(h.startswith(f"## {name}") for h in headings), item

    walk, loop = (
        "`walk` command, quick, 0.5 m/s (`walk`)",
        next(
            m
            for m in _bench_run("seventeenth_round", "speed_full1")["targets"]
            if m.startswith("closed loop: camera 2 Hz")
        ),
    )
    share = "closed loop: camera rendering + frame pipeline, share of the loop (`closed_loop`)"
    env = "Gymnasium env without camera (`env`, `no_camera`)"
    met = [
        ("seventeenth_round", "speed_full"),
        ("seventeenth_round", "speed_second"),
        ("fourteenth_round", "speed_full"),
    ]
    slow = [("sixteenth_round", "speed_full"), ("sixteenth_round", "speed_second")]
    slow += [("eighteenth_round", "speed_full"), ("eighteenth_round", "speed_second")]
    for round_dir, stem in met:  # walk: met in the seventeenth and fourteenth rounds' series
        assert _median_target(_series(round_dir, stem), walk) >= 10.0, (round_dir, stem)
    for round_dir, stem in slow:  # missed in the sixteenth and eighteenth rounds'
        assert _median_target(_series(round_dir, stem), walk) < 10.0, (round_dir, stem)
    loops = {
        (round_dir, stem): _median_target(_series(round_dir, stem), loop)
        for round_dir, stem in [
            *met,
            *slow,
            ("fourteenth_round", "later_speed_full"),
            ("fifteenth_round", "speed_full"),
        ]
    }
    assert min(loops.values()) < 6.0 <= max(loops.values())  # met in some series, missed in others
    for round_dir, stem in loops:  # rendering + frame pipeline: never met
        assert _median_target(_series(round_dir, stem), share) > 25.0, (round_dir, stem)
    env_missed = [k for k in loops if _median_target(_series(*k), env) < 150.0]  # the env: met but in one series
    assert env_missed == [("sixteenth_round", "speed_second"), ("eighteenth_round", "speed_full")]
    for stem in ("speed_full", "speed_second"):  # the reference controller below 70 %, the compiled one above
        series = _series("seventeenth_round", stem)
        for world in ("flat", "paper_sim"):
            assert _median_target(series, f"controller-only walking / bare stepping, {world} (`locomotion`)") < 70.0
            assert (
                _median_target(
                    series, f"compiled controller walking / bare stepping, {world} (`locomotion`, `compiled`)"
                )
                >= 70.0
            )


def test_the_eighteenth_rounds_prose_is_its_runs():
    """docs/performance.md's sentences under the eighteenth round's tables: what missed, the steal, the quoted ranges."""
    perf = _prose("docs/performance.md")
    stems = ("speed_full", "speed_second")
    runs = [r for stem in stems for r in _series("eighteenth_round", stem)]
    walk = "`walk` command, quick, 0.5 m/s (`walk`)"
    loop = next(m for m in runs[0]["targets"] if m.startswith("closed loop: camera 2 Hz"))
    for series in (runs[:3], runs[3:]):
        assert _median_target(series, loop) < 6.0 and _median_target(series, walk) < 10.0
    assert "Both series miss the closed loop's 6x and the `walk` command's 10x in their medians" in perf
    readme = _prose("README.md")
    assert "The eighteenth round's two series of the same code on that VM, in a slower state" in readme
    assert 'miss both 6x and 10x (docs/performance.md, "Eighteenth round")' in readme
    steal = [
        _bench_json("eighteenth_round", f"{stem}{k}")["machine"]["load"]["steal_s"] for stem in stems for k in (1, 2, 3)
    ]
    assert sum(x >= 1.0 for x in steal) == 5 and "five runs of six saw a second or more of steal" in perf
    assert (
        f"bare stepping in the closed-loop bench ran at {_quoted_range(runs, 'bare_step_rtf_median', unit='x')} ("
        in perf
    )
    assert f"({_quoted_range(runs, 'closed_loop_rtf_cpu_median', unit='x')}, `closed_loop_rtf_cpu_median`)" in perf
    assert f"rendering {_quoted_range(runs, 'render_share_median', 100, ' %')} of the loop" in perf
    assert f"frame pipeline {_quoted_range(runs, 'frame_pipeline_share_median', 100, ' %')}." in perf


def test_the_readme_says_bare_stepping_fell_further_than_the_loop_in_the_slow_state():
    """The two ratio rows' paragraph: the eighteenth round's closed loop kept a larger share of bare stepping."""

    def share(round_dir, stems):
        return _median([r["closed_loop"]["closed_loop_vs_bare"] for stem in stems for r in _series(round_dir, stem)])

    both = ("speed_full", "speed_second")
    assert share("eighteenth_round", both) > share("seventeenth_round", both)
    readme = _prose("README.md")
    assert "in the eighteenth round's slow state of the VM it fell further than the loop did" in readme
