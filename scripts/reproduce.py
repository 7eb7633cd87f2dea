"""Reproduce the paper's experiments in one command: collect -> train -> map -> stream -> trials.

Example::

    go2trav reproduce --quick --out runs/reproduce_quick     # ~10-20 min on 2 cores
    go2trav reproduce --out runs/reproduce                   # the full study

Each step runs the same subcommand a user would run, into its own folder under OUT
(``collect/``, ``train/``, ``map/``, ``stream/`` and ``stream_gentle/`` (the harsh and the
paper-like continual-learning stream), ``trials/`` with slip weights,
``trials_wsim/`` with the paper's w_sim, ``campaign/``: chains of trials on ``novel_sim``,
terrain the model never saw, with retention trials on ``paper_sim`` in the full mode; in full
mode also ``benchmark/``, ``go2trav benchmark --worlds 3`` on generated worlds), then ``OUT/report.md``
gathers every table (Table I, Delta tau, Table II, the navigation table) and figure, the
paper's numbers beside ours, and notes on where the simulation differs from the paper's.
``OUT/reproduce.json`` records each step's command, wall time and exit status. A step that
fails is reported and the steps that need its output are skipped.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: (quick, full) settings of each step
PLAN = {
    "collect_minutes": (2.0, 10.0),
    "views": (8, 8),
    "map_minutes": (1.0, 3.0),
    "stream_seeds": ("42-43", "42-46"),
    "stream_orders": ("1", "3"),
    "trials": (1, 5),
    "trial_scenario": ("quick", "paper_sim"),
    # the campaign on terrain the model never saw (novel_sim): trials per chain, seeds, methods, retention
    "campaign_trials": (4, 10),
    "campaign_seeds": (1, 3),
    "campaign_methods": ("offline,clp", "offline,clp,replay,naive,oracle"),
    "campaign_retention": (None, "paper_sim"),
    # full: the README's learning campaign (refit candidates, multi-view samples); quick keeps the
    # paper's candidate protocol, which fits the demo's time
    "campaign_config": (None, "campaign_refit.yaml"),
    # full: Table II with refit candidates (README "Refit candidates in the stream study"); quick
    # keeps the paper's candidate protocol and its lr sensitivity table
    "stream_config": (None, "stream_refit.yaml"),
}
#: experiment files of the README's runs (configs/ at the repository root)
CONFIGS_DIR = Path(__file__).resolve().parents[1] / "configs"


def _config_args(step: str, q: int) -> list[str]:
    """``--config configs/FILE`` for a step whose PLAN entry names an experiment file in this mode."""
    name = PLAN[step][q]
    return ["--config", str(CONFIGS_DIR / name)] if name else []


DIFFERENCES = """\
## Where this simulation differs from the paper's

- Simulator and controller: PyBullet with our own QP trot controller, not Isaac Sim with
  the Go2's stock controller. Contacts are rigid, so mean normal GRF, CoT and loading rate
  carry little terrain information (the paper also fuses only slip and traction in sim).
- Backbone: the weight-free texture backbone, not DINOv3 (no weights can be downloaded
  here; `--backbone dinov3` takes local weights).
- Foot: a 22 mm sphere that rolls about 1 cm per stance, so planar slip on friction 0.45
  is only 1.9x that on 1.1 over the physical stance (1.4x between the contact tracker's
  touchdown and liftoff, which come after the touchdown slide).
- Traction index: the GRF estimate comes from commanded torques, and on low-friction
  ground the controller demands *more* tangential force while correcting slips, so the
  traction index is higher there; with the paper's sign (+1) its score points the wrong
  way in this simulation and lowers Delta tau under w_sim.
- Candidates (full mode's campaign, `configs/campaign_refit.yaml`): every third CL-P / Replay
  candidate is refitted on all the learner holds instead of 50 steps from the deployed model,
  and the trial learner's samples pair each contact with up to 8 views, as the offline data;
  the paper's protocol (quick mode) does not change a path on `novel_sim` (README).
- Candidates (full mode's Table II, `configs/stream_refit.yaml`): the same refits every third
  CL-P / Replay candidate, so the learners also hold the initial floor fit split, which their
  step candidates replay (the paper's stream study replays online contacts only); quick mode
  runs the paper's protocol and its lr sensitivity table.
- Association views: each contact is paired with up to 8 pre-touchdown views of its cell
  (`collect --views 8`; the paper uses the most recent view only). With one view, the
  regressor only ever sees terrain from < 1 m and the map's distant patches are out of
  distribution.
- Continual-learning streams: recorded in simulation, not on hardware: `stream` (friction
  0.8, 0.3, 0.3, harsher than the paper's foams) and `stream_gentle` (0.8, 0.6, 0.45). The
  candidate lr, which the paper does not give, is calibrated on the floor data before the
  stream (null candidates; see the stream report).
- Navigation trials: start poses are perturbed by up to 5 cm / 0.05 rad per trial (seeded)
  so that trials of a deterministic simulator are not identical copies. The learned methods
  fuse planar slip only (`--weights slip`): with the paper's w_sim the inverted traction
  score cancels most of the slip contrast and the planner crosses the ice (second table).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="small settings that finish in ~10 minutes")
    parser.add_argument("--out", required=True, help="run folder")
    parser.add_argument("--workers", type=int, default=2, help="parallel trial processes")
    parser.add_argument("--seed", type=int, default=0, help="seed of every step (collect route, split, trials)")


def _step(name: str, argv: list[str], log: list[dict], prefix: str = "reproduce") -> bool:
    """Run ``go2trav ARGV`` in this process, append its record to ``log``; True when it exited 0."""
    from scripts.cli import main

    print(f"[{prefix}] {name}: go2trav {' '.join(argv)}", flush=True)
    t0 = time.perf_counter()
    try:
        rc = main(argv)
        error = None
    except Exception as exc:  # a failed step is reported; later steps that need it are skipped
        rc, error = 1, f"{type(exc).__name__}: {exc}"
    if rc == 130:  # the step was interrupted (Ctrl-C): so is the whole run, not just this step
        raise KeyboardInterrupt
    log.append(
        {
            "step": name,
            "argv": argv,
            "rc": rc,
            "wall_s": round(time.perf_counter() - t0, 1),
            **({"error": error} if error else {}),
        }
    )
    return rc == 0


def _section(title: str, path: Path, figures: list[str], base: Path) -> str:
    """A sub-report under its own heading, its image links made relative to ``base``."""
    import re

    if not path.is_file():
        return f"## {title}\n\n(not produced: the step failed or was skipped)\n"
    sub = path.parent.relative_to(base).as_posix()
    lines = path.read_text().strip().splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]  # the section heading replaces the title
    body = "\n".join("#" + ln if ln.startswith("#") else ln for ln in lines)  # demote sub-headings
    body = re.sub(r"!\[([^\]]*)\]\((?![a-z]+:|/)([^)]+)\)", lambda m: f"![{m.group(1)}]({sub}/{m.group(2)})", body)
    figs = [f"![{f}]({sub}/{f})" for f in figures if (path.parent / f).is_file() and f"{sub}/{f}" not in body]
    return f"## {title}\n\n{body.strip()}" + ("\n\n" + "\n".join(figs) if figs else "") + "\n"


def _first_change(got, default, prefix: str = "") -> str | None:
    """The dotted name of the first leaf where ``got`` differs from ``default`` (nested dicts)."""
    if isinstance(got, dict) and isinstance(default, dict):
        for key in default:
            name = _first_change(got.get(key), default[key], f"{prefix}{key}.")
            if name is not None:
                return name
        return None
    return None if got == default else prefix.rstrip(".")


def _refuse_a_changed_tree(args: argparse.Namespace) -> None:
    """reproduce runs its fixed plan (PLAN and the configs/ files), not the experiment tree: a
    ``--config`` that changes the tree is refused by the first key it changes, not ignored. A
    run's own ``config.yaml`` (the default tree) is accepted, so it reruns as it says."""
    from common.config import config_to_dict
    from scripts.config import ExperimentConfig
    from scripts.errors import UserError

    exp = getattr(args, "experiment", None)
    if exp is None:
        return
    got, default = config_to_dict(exp), config_to_dict(ExperimentConfig())
    got.pop("args", None)
    default.pop("args", None)
    key = _first_change(got, default)
    if key is not None:
        raise UserError(
            f"--config key {key!r}: reproduce runs its fixed plan and does not use the experiment tree; "
            "give --config to the steps (collect, train, map, stream, trials, campaign) instead"
        )


def run(args: argparse.Namespace) -> int:
    from scripts.io import write_json_atomic, write_text_atomic

    _refuse_a_changed_tree(args)
    q = 0 if args.quick else 1
    out = Path(args.out)  # a rerun starts clean: `--overwrite` moved an earlier run aside (scripts.argcheck)
    out.mkdir(parents=True, exist_ok=True)
    log: list[dict] = []
    t0 = time.perf_counter()
    d = {
        k: out / k
        for k in (
            "collect",
            "train",
            "map",
            "stream",
            "stream_gentle",
            "trials",
            "trials_wsim",
            "campaign",
            "benchmark",
        )
    }
    ok_collect = _step(
        "collect",
        [
            "collect",
            "--scenario",
            "paper_sim",
            "--minutes",
            str(PLAN["collect_minutes"][q]),
            "--views",
            str(PLAN["views"][q]),
            "--seed",
            str(args.seed),
            "--out",
            str(d["collect"]),
            "--no-progress",
        ],
        log,
    )
    ok_train = ok_collect and _step(
        "train",
        ["train", "--data", str(d["collect"]), "--out", str(d["train"]), "--seed", str(args.seed), "--no-progress"]
        + (["--max-epochs", "60"] if args.quick else []),
        log,
    )
    model = d["train"] / "model.pt"
    if ok_train:
        _step(
            "map",
            [
                "map",
                "--scenario",
                "paper_sim",
                "--model",
                str(model),
                "--minutes",
                str(PLAN["map_minutes"][q]),
                "--seed",
                str(args.seed + 1),
                "--out",
                str(d["map"]),
                "--no-progress",
            ],
            log,
        )
    for world in ("stream", "stream_gentle"):  # the harsh stream and the paper-like one
        _step(
            world,
            [
                "stream",
                "--scenario",
                world,
                "--seeds",
                PLAN["stream_seeds"][q],
                "--stream-orders",
                PLAN["stream_orders"][q],
                "--out",
                str(d[world]),
                "--no-progress",
            ]
            + (["--quick"] if args.quick else [])
            + _config_args("stream_config", q),
            log,
        )
    if ok_train:
        trials = [
            "trials",
            "--scenario",
            PLAN["trial_scenario"][q],
            "--model",
            str(model),
            "--trials",
            str(PLAN["trials"][q]),
            "--seed",
            str(args.seed),
            "--workers",
            str(args.workers),
            "--no-progress",
        ]
        _step("trials", trials + ["--methods", "offline,clp,naive,oracle", "--out", str(d["trials"])], log)
        _step(
            "trials_wsim",
            trials + ["--methods", "offline,clp", "--weights", "sim", "--out", str(d["trials_wsim"])],
            log,
        )
        retention = PLAN["campaign_retention"][q]
        _step(
            "campaign",
            [
                "campaign",
                "--scenario",
                "novel_sim",
                "--model",
                str(model),
                "--methods",
                PLAN["campaign_methods"][q],
                "--trials",
                str(PLAN["campaign_trials"][q]),
                "--seeds",
                f"{args.seed}-{args.seed + PLAN['campaign_seeds'][q] - 1}",
                "--workers",
                str(args.workers),
                "--out",
                str(d["campaign"]),
                "--no-progress",
            ]
            + (["--retention-scenario", retention, "--retention-trials", "3"] if retention else [])
            + _config_args("campaign_config", q),
            log,
        )
    if not args.quick:  # unseen worlds: the generated-worlds benchmark (its own collect/train per world)
        bench = ["benchmark", "--worlds", "3", "--seed", str(args.seed), "--workers", str(args.workers)]
        _step("benchmark", bench + ["--out", str(d["benchmark"]), "--no-progress"], log)
    wall = time.perf_counter() - t0
    write_json_atomic(out / "reproduce.json", {"quick": args.quick, "wall_s": round(wall, 1), "steps": log})

    def status(step: dict) -> str:
        return "ok" if step["rc"] == 0 else f"FAILED ({step.get('error') or 'exit status ' + str(step['rc'])})"

    steps = "\n".join(f"| {s['step']} | {status(s)} | {s['wall_s']} |" for s in log)
    parts = [
        f"# go2-traversability: reproduction of the paper's experiments ({'quick' if args.quick else 'full'})",
        "",
        f"Total wall time {wall / 60:.1f} min on this machine. Each section is the report of the "
        "subcommand that produced it; the paper's numbers stand beside ours.",
        "",
        "| step | status | wall (s) |",
        "| --- | --- | --- |",
        steps,
        "",
        "## Data collection\n\n```json\n"
        + ((d["collect"] / "summary.json").read_text().strip() if (d["collect"] / "summary.json").is_file() else "{}")
        + "\n```\n",
        _section("Offline prediction (Table I)", d["train"] / "report.md", ["reliability.png", "scatter.png"], out),
        _section("Traversability map (Delta tau)", d["map"] / "report.md", ["tau.png", "mean_planar_slip_m.png"], out),
        _section(
            "Continual learning (Table II, Fig. 2), harsh stream",
            d["stream"] / "report.md",
            ["fig2_anchor_nll.png"],
            out,
        ),
        _section(
            "Continual learning (Table II, Fig. 2), gentle stream",
            d["stream_gentle"] / "report.md",
            ["fig2_anchor_nll.png"],
            out,
        ),
        _section("Navigation trials", d["trials"] / "report.md", ["paths.png", "tau_offline.png", "tau_clp.png"], out),
        _section("Navigation trials with the paper's w_sim", d["trials_wsim"] / "report.md", ["paths.png"], out),
        _section(
            "Navigation after adaptation (campaign on novel_sim)",
            d["campaign"] / "report.md",
            ["campaign.png", "paths.png"],
            out,
        ),
        *([] if args.quick else [_section("Generated worlds", d["benchmark"] / "report.md", ["benchmark.png"], out)]),
        DIFFERENCES,
    ]
    write_text_atomic(out / "report.md", "\n".join(parts))
    failed = [s["step"] for s in log if s["rc"] != 0]
    print(
        f"[reproduce] done in {wall / 60:.1f} min{'; failed: ' + ', '.join(failed) if failed else ''}; "
        f"wrote {out / 'report.md'}"
    )
    return 1 if failed else 0
