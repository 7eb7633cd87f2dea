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
from tests.scripts.bad_input_cases import CASES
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
        "patches0": QUICK.replace("patches:\n  - {surface: ice, rect: [3.0, 1.8, 5.0, 4.6]}", "patches: 0").encode(),
    }
    for name, data in scen.items():
        (d / f"{name}.yaml").write_bytes(data)
    (d / "cfg_malformed.yaml").write_text("train: [unclosed\n")
    (d / "cfg_list.yaml").write_text("- 1\n")
    (d / "cfg_unknown.yaml").write_text("optimiser: {lr: 1}\n")
    (d / "cfg_epochs.yaml").write_text("train: {max_epochs: -1}\n")
    (d / "cfg_train_nan.yaml").write_text("train: {min_delta: .nan}\n")
    (d / "cfg_costmap_inf.yaml").write_text("costmap: {footprint_padding_m: .inf}\n")
    (d / "cfg_continual_nan.yaml").write_text("n_boot: 100\ncontinual: {lambda_e: .nan}\n")  # stream's own
    (d / "cfg_costmap_list.yaml").write_text("costmap: [1, 2]\n")
    (d / "cfg_controller.yaml").write_text("controller: {backend: fortran}\n")
    (d / "cfg_controller_gain.yaml").write_text("controller: {swing_kp: 500}\n")
    (d / "cfg_grf_backend.yaml").write_text("contacts: {grf: {backend: fortran}}\n")
    (d / "cfg_turning_radius.yaml").write_text("navigator: {turning_radius_m: 1.0e10}\n")
    (d / "cfg_args_empty.yaml").write_text("command: collect\nargs: {session_id: ' '}\n")
    (d / "cfg_contacts_compiled.yaml").write_text("contacts: {grf: {backend: compiled}}\n")
    (d / "cfg_map_alpha.yaml").write_text("map: {ema_alpha: 0.5}\n")
    (d / "cfg_retention.yaml").write_text("campaign: {methods: [oracle], retention_scenario: atlantis}\n")
    (d / "cfg_no_seeds.yaml").write_text("campaign: {methods: [oracle], seeds: []}\n")
    (d / "cfg_max_time.yaml").write_text("trials: {methods: [oracle], max_time_s: .nan}\n")
    (d / "cfg_notutf8.yaml").write_bytes(b"train: {}\n# \xff\n")
    (d / "a_file").write_text("x")
    (d / "nonempty").mkdir()
    (d / "nonempty" / "earlier.json").write_text("{}")
    (d / "empty").mkdir()
    (d / "other_campaign").mkdir()  # a campaign folder of another campaign, for campaign --resume
    (d / "other_campaign" / "campaign.json").write_text('{"scenario": "stream"}')
    np.savez(d / "nokeys.npz", foo=np.zeros(3))
    np.savez(d / "costmap.npz", tau=np.ones((30, 30)), origin_xy=np.zeros(2), resolution_m=0.1)
    (d / "lattice.json").write_bytes((ROOT / "tests" / "data" / "nav2_lattice" / "5cm_0.5m_diff.json").read_bytes())
    (d / "prims.json").write_text("{not json")
    _shards(d / "good")
    (d / "with_anchor" / "anchor").mkdir(parents=True)  # a stream layout that brings DATA/anchor
    (d / "recorded").mkdir()  # a stream recording's DATA: recording.json names its scenario
    (d / "recorded" / "recording.json").write_text('{"key": "k", "scenario": "stream"}')
    (d / "recorded_bad").mkdir()
    (d / "recorded_bad" / "recording.json").write_text("{cut short")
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


def test_the_readme_gives_the_generators_turning_radius_bound():
    from planning.primitives import MAX_TURNING_RADIUS_CELLS

    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert f"a turning radius is at most {MAX_TURNING_RADIUS_CELLS} grid cells" in readme


def _valued_flags() -> list[tuple[str, str, int]]:
    """(command, --flag, how many values it takes at least) for every flag of every command that takes one."""
    from scripts.cli import build_parser

    sub = build_parser()._subparsers._group_actions[0].choices
    return [
        (name, next(s for s in a.option_strings if s.startswith("--")), a.nargs if isinstance(a.nargs, int) else 1)
        for name, p in sub.items()
        for a in p._actions
        if a.option_strings and a.nargs != 0 and any(s.startswith("--") for s in a.option_strings)
    ]


def test_an_empty_value_is_refused_for_every_flag_of_every_command(capsys):
    """``--costmap ''`` once read as not given, and ``--out ''`` as the current folder."""
    flags = _valued_flags()
    assert len(flags) > 100 and len({c for c, _, _ in flags}) == 13  # every command's flags
    for command, flag, n in flags:
        assert main([command, flag, *[" "] * n]) == 2, (command, flag)
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"go2trav {command}: error: argument {flag}: must not be empty")
