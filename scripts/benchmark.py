"""Generated-worlds benchmark: draw N unseen worlds, then collect, train, map and run trials on each.

Example::

    go2trav benchmark --worlds 10 --seed 0 --workers 2 --out runs/benchmark
    go2trav benchmark --worlds 1 --collect-minutes 0.5 --map-minutes 0.3 --max-time 20 \\
        --max-epochs 5 --out runs/benchmark_tiny          # a smoke run of a few minutes

World ``i`` is drawn by :mod:`envs.world.generator` from seed ``1000 * SEED + i`` and kept only
when the oracle planner finds a bad-free route on its ground truth
(:func:`planning.oracle_route.bad_free_route`); the scenario files go to
``OUT/worlds/world_<i>.yaml``. On each world the benchmark runs the commands a user runs,
into ``OUT/world_<i>/``: ``collect`` (``--collect-minutes``, ``--views``), ``train``, ``map``
(``--map-minutes``; Delta tau under the weights the trials use, w_sim beside it) and
``trials --methods oracle,offline,naive`` (``--trials`` each, ``--max-time`` sim s). Worlds
run in parallel (``--workers`` processes, or Ray tasks with ``--backend ray``); each
world's step output goes to ``OUT/world_<i>/log.txt`` and its figures, as it finishes, to a
line of ``OUT/worlds.jsonl``. At the end it writes ``OUT/summary.json``
(per-world figures and step times; median and IQR over worlds of Delta tau and of
offline - oracle E_bad; success and failed plans per trial by method), ``OUT/report.md`` and
``OUT/benchmark.png``. A world whose step fails is reported with its error; the command
then exits 1.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from scripts.benchmark_report import METHODS, WITHIN_PP, aggregate, format_value, world_figures, write_outputs
from scripts.pool import add_parallel_arguments


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--worlds", type=int, required=True, help="number of generated worlds")
    parser.add_argument("--seed", type=int, default=0, help="seed of the worlds and of every step")
    add_parallel_arguments(parser, "worlds")
    parser.add_argument("--collect-minutes", type=float, default=3.0, help="collect: simulated minutes per world")
    parser.add_argument("--views", type=int, default=8, help="collect: views associated with each contact")
    parser.add_argument("--max-epochs", type=int, default=None, help="train: epoch limit (default: train's)")
    parser.add_argument("--map-minutes", type=float, default=1.5, help="map: simulated minutes per world")
    parser.add_argument("--trials", type=int, default=1, help="trials per method and world")
    parser.add_argument("--max-time", type=float, default=180.0, help="time limit per trial, sim s")
    parser.add_argument(
        "--weights",
        default=None,
        help="fusion weights of map and trials (default: the trials' default, printed in the summary)",
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--out", required=True, help="output folder")


#: flag dest -> experiment-tree key: `--config` YAML and these flags set the same keys
CONFIG_BINDINGS = {"seed": ("seed", None)}


@dataclass(frozen=True)
class WorldSpec:
    """What one world's run needs (picklable: it crosses into a worker process or a Ray task)."""

    index: int
    seed: int
    scenario: str  # the world's scenario file
    out: str  # the world's run folder
    collect_minutes: float
    views: int
    max_epochs: int | None
    map_minutes: float
    trials: int
    max_time_s: float
    weights: str
    config: str | None = None  # an experiment-tree YAML passed to collect, map and trials


def trials_default_weights() -> str:
    """The ``--weights`` that ``go2trav trials`` uses when none is given."""
    from scripts import trials

    p = argparse.ArgumentParser()
    trials.add_arguments(p)
    return str(p.get_default("weights"))


def world_seed(seed: int, index: int) -> int:
    """The generator seed of world ``index`` (worlds of different ``--seed`` differ for N <= 1000)."""
    return 1000 * int(seed) + int(index)


def oracle_route_check(scenario, experiment=None):
    """:func:`planning.oracle_route.bad_free_route` on ``scenario``'s ground truth, with the
    costmap, navigator and oracle tau of the trials (``experiment``: their configuration)."""
    from envs.world.groundtruth import GroundTruth
    from planning.oracle_route import bad_free_route
    from scripts.closed_loop import ORACLE_UNFAVORABLE_TAU
    from scripts.config import ExperimentConfig

    exp = experiment or ExperimentConfig()
    res = exp.map.resolution_m
    gt = GroundTruth(scenario)
    return bad_free_route(
        gt.favorable_raster(res),
        gt.wall_raster(res),
        res,
        scenario.start,
        scenario.goal,
        ORACLE_UNFAVORABLE_TAU,
        exp.costmap,
        exp.navigator,
    )


def draw_worlds(n: int, seed: int, folder: Path, experiment=None) -> list[dict]:
    """Draw ``n`` worlds with a bad-free oracle route and write them to ``folder/world_<i>.yaml``;
    returns one record per world (file, generator seed, attempts, the route check)."""
    import yaml

    from envs.world.generator import GenerationError, generate_scenario
    from scripts.errors import UserError
    from scripts.io import write_text_atomic

    folder.mkdir(parents=True, exist_ok=True)
    worlds = []
    for i in range(n):
        checks: list = []

        def accept(scn):
            checks.append(oracle_route_check(scn, experiment))
            return checks[-1].reason or None

        try:
            g = generate_scenario(world_seed(seed, i), accept=accept)
        except GenerationError as exc:
            raise UserError(f"--seed {seed}: world {i}: {exc}") from None
        path = write_text_atomic(folder / f"world_{i:02d}.yaml", yaml.safe_dump(g.data, sort_keys=False))
        s = g.scenario
        worlds.append(
            {
                "world": i,
                "scenario": str(path),
                "name": s.name,
                "generator_seed": world_seed(seed, i),
                "attempts": g.attempts,
                "size_m": list(s.size),
                "goal_distance_m": round(s.goal_distance_m(), 2),
                "surfaces": {k: {"friction": v.friction, "favorable": v.favorable} for k, v in s.surfaces.items()},
                "oracle_route": {
                    "length_m": round(checks[-1].length_m, 2),
                    "clearance_m": round(checks[-1].clearance_m, 3),
                },
            }
        )
    return worlds


def step_config(experiment, out: Path) -> str | None:
    """Where ``--config`` changed the experiment tree: write it (less scenario and seed, which
    each world sets) to ``out/experiment.yaml`` for the collect, map and trials steps and return
    its path; ``None`` when the tree is all defaults (the steps then run with theirs)."""
    import yaml

    from common.config import config_to_dict
    from scripts.config import ExperimentConfig
    from scripts.io import write_text_atomic

    def tree(exp) -> dict:
        return {k: v for k, v in config_to_dict(exp).items() if k not in ("args", "scenario", "seed")}

    t = tree(experiment)
    if t == tree(ExperimentConfig()):
        return None
    return str(write_text_atomic(Path(out) / "experiment.yaml", yaml.safe_dump(t, sort_keys=False)))


def _world_steps(spec: WorldSpec) -> list[tuple[str, list[str]]]:
    d = Path(spec.out)
    cfg = ["--config", spec.config] if spec.config else []
    model = str(d / "train" / "model.pt")
    common = ["--scenario", spec.scenario, "--no-progress"]
    return [
        (
            "collect",
            ["collect", *common, "--minutes", str(spec.collect_minutes), "--views", str(spec.views)]
            + ["--seed", str(spec.seed), "--out", str(d / "collect"), *cfg],
        ),
        (
            "train",
            [
                "train",
                "--data",
                str(d / "collect"),
                "--out",
                str(d / "train"),
                "--seed",
                str(spec.seed),
                "--no-progress",
            ]
            + (["--max-epochs", str(spec.max_epochs)] if spec.max_epochs else []),
        ),
        (
            "map",
            ["map", *common, "--model", model, "--minutes", str(spec.map_minutes), "--weights", spec.weights]
            + ["--seed", str(spec.seed + 1), "--out", str(d / "map"), *cfg],
        ),
        (
            "trials",
            ["trials", *common, "--model", model, "--methods", ",".join(METHODS), "--trials", str(spec.trials)]
            + ["--seed", str(spec.seed), "--max-time", str(spec.max_time_s), "--weights", spec.weights]
            + ["--workers", "1", "--keep-going", "--out", str(d / "trials"), *cfg],
        ),
    ]


def run_world(spec: WorldSpec) -> dict:
    """Run collect, train, map and trials on one world (each step as ``go2trav STEP ...`` in
    this process, output to ``OUT/world_<i>/log.txt``) and gather its figures."""
    from scripts.reproduce import _step

    d = Path(spec.out)
    d.mkdir(parents=True, exist_ok=True)
    log: list[dict] = []
    t0 = time.perf_counter()
    with (
        open(d / "log.txt", "a", encoding="utf-8") as fh,
        contextlib.redirect_stdout(fh),
        contextlib.redirect_stderr(fh),
    ):
        for name, argv in _world_steps(spec):
            if not _step(name, argv, log, prefix=f"benchmark world {spec.index}"):
                break
    record = {"world": spec.index, "wall_s": round(time.perf_counter() - t0, 1), "steps": log}
    record.update(world_figures(d))
    failed = [s for s in log if s["rc"] != 0]
    if failed:
        s = failed[0]
        record["error"] = f"{s['step']}: {s.get('error') or 'exit status ' + str(s['rc'])} (see {d / 'log.txt'})"
    return record


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from scripts.config import ExperimentConfig
    from scripts.errors import parse_weights_arg
    from scripts.pool import run_tasks

    exp = getattr(args, "experiment", None) or ExperimentConfig()
    weights = args.weights or trials_default_weights()
    parse_weights_arg(weights)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    config = step_config(exp, out)
    t0 = time.perf_counter()
    print(f"[benchmark] drawing {args.worlds} world(s) into {out / 'worlds'}", flush=True)
    worlds = draw_worlds(args.worlds, exp.seed, out / "worlds", exp)
    specs = [
        WorldSpec(
            index=w["world"],
            seed=exp.seed,
            scenario=str(Path(w["scenario"]).resolve()),
            out=str((out / f"world_{w['world']:02d}").resolve()),
            collect_minutes=args.collect_minutes,
            views=args.views,
            max_epochs=args.max_epochs,
            map_minutes=args.map_minutes,
            trials=args.trials,
            max_time_s=args.max_time,
            weights=weights,
            config=config,
        )
        for w in worlds
    ]
    records: dict[int, dict] = {}
    bar = tqdm(total=len(specs), unit="world", desc="benchmark", disable=None if not args.no_progress else True)

    jsonl = out / "worlds.jsonl"  # one line per finished world: an interrupted run keeps them
    jsonl.write_text("")

    def on_result(r: dict) -> None:
        records[r["world"]] = r
        with jsonl.open("a") as fh:
            fh.write(json.dumps(r) + "\n")
        bar.update(1)
        d = r.get("delta_tau")
        bar.write(
            f"[benchmark] world {r['world']}: "
            + (
                f"FAILED ({r['error']})"
                if r.get("error")
                else f"Delta tau {format_value(d)}, offline - oracle E_bad {format_value(r.get('offline_minus_oracle_e_bad_pp'), 2)} pp"
            )
            + f", {r['wall_s'] / 60:.1f} min"
        )

    try:
        run_tasks(run_world, specs, args.workers, args.backend, on_result)
    finally:
        bar.close()
    per_world = [records[w["world"]] for w in worlds]
    summary = {
        "seed": exp.seed,
        "weights": weights,
        "workers": args.workers,
        "backend": args.backend,
        "budget": {
            "collect_minutes": args.collect_minutes,
            "views": args.views,
            "max_epochs": args.max_epochs,
            "map_minutes": args.map_minutes,
            "trials": args.trials,
            "max_time_s": args.max_time,
        },
        "wall_s": round(time.perf_counter() - t0, 1),
        "aggregate": aggregate(per_world),
        "worlds": worlds,
        "per_world": per_world,
        "specs": [asdict(s) for s in specs],
    }
    write_outputs(out, summary)
    a = summary["aggregate"]
    print(
        f"[benchmark] {a['worlds']} world(s) in {summary['wall_s'] / 60:.1f} min: median Delta tau "
        f"{format_value(a['delta_tau']['median'])} (w_sim {format_value(a['delta_tau_wsim']['median'])}), offline within "
        f"{WITHIN_PP:g} pp of oracle on {a['offline_within_worlds']}/{a['offline_within_of']}; "
        f"wrote {out}/summary.json, report.md, benchmark.png, worlds/, world_*/"
    )
    return 1 if a["worlds_failed"] else 0
