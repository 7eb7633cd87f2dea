"""Train a PPO agent (stable-baselines3, MultiInputPolicy) on a Go2 terrain env.

Writes ``policy.zip`` (the SB3 model), ``learning_curve.png`` (episode return against
environment steps), ``episodes.json`` (every finished episode) and ``summary.json`` under
``--out``. Needs the ``rl`` extra (``pip install -e .[rl]``).

Example::

    go2trav rl --steps 2048 --env Go2Terrain-v0 --scenario quick --out runs/rl_quick
    go2trav rl --steps 20000 --env Go2TerrainMap-v0 --model runs/train/model.pt --out runs/rl_map
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from scripts.argcheck import DEFAULT_SCENARIO
from scripts.errors import UserError

ENVS = ("Go2Terrain-v0", "Go2TerrainMap-v0")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, required=True, help="environment steps to train for")
    parser.add_argument("--env", default="Go2Terrain-v0", choices=ENVS, help="environment id")
    parser.add_argument("--out", required=True, help="run folder to write")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="built-in scenario name or YAML path")
    parser.add_argument("--model", default=None, help="traversability model checkpoint (Go2TerrainMap-v0)")
    parser.add_argument("--n-steps", type=int, default=None, help="PPO rollout length (default: min(2048, steps))")
    parser.add_argument("--batch-size", type=int, default=64, help="PPO minibatch size")
    parser.add_argument("--epochs", type=int, default=10, help="PPO epochs per update")
    parser.add_argument("--seed", type=int, default=0, help="seed of the env and the policy")
    parser.add_argument(
        "--start-noise", type=float, default=0.0, help="half width (m) of the random start around the scenario's start"
    )
    parser.add_argument(
        "--max-episode-s", type=float, default=None, help="episode time limit in sim seconds (default 180 s)"
    )


def _check(args: argparse.Namespace) -> None:
    if args.steps < 1:
        raise UserError(f"--steps must be >= 1, got {args.steps}")
    if args.n_steps is not None and args.n_steps < 2:
        raise UserError(f"--n-steps must be >= 2, got {args.n_steps}")
    if args.batch_size < 2 or args.epochs < 1:
        raise UserError("--batch-size must be >= 2 and --epochs >= 1")
    if args.env == "Go2TerrainMap-v0":
        if args.model is None:
            raise UserError("--env Go2TerrainMap-v0 needs --model (a traversability model checkpoint)")
        if not Path(args.model).is_file():
            raise UserError(f"--model '{args.model}' does not exist")
    if args.max_episode_s is not None and args.max_episode_s <= 0:
        raise UserError(f"--max-episode-s must be > 0, got {args.max_episode_s}")


def _plot(episodes: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scripts.io import save_figure_atomic

    fig, ax = plt.subplots(figsize=(6, 3.5))
    if episodes:
        xs = [e["end_step"] for e in episodes]
        ys = [e["return"] for e in episodes]
        ax.plot(xs, ys, "o-", ms=3, lw=1)
    else:
        ax.text(0.5, 0.5, "no episode finished", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    save_figure_atomic(fig, path)


def _env_controller_backend(args: argparse.Namespace) -> str:
    """The tree's ``controller.backend`` for the envs, which take no other controller setting and
    no contact-tracker setting: a ``--config`` that changes one is refused by name rather than ignored."""
    import dataclasses

    from envs.go2.controller_config import ControllerConfig
    from scripts.config import experiment_contacts, experiment_controller
    from traversability.contacts.config import ContactTrackerConfig

    controller = experiment_controller(args)
    if dataclasses.replace(controller, backend=ControllerConfig().backend) != ControllerConfig():
        raise UserError(
            "--config key 'controller': the Gymnasium envs take only controller.backend; "
            "other controller settings are not used by `rl`"
        )
    if experiment_contacts(args) != ContactTrackerConfig():
        raise UserError("--config key 'contacts': the Gymnasium envs take no contact-tracker setting; `rl` uses none")
    return controller.backend


#: flag dest -> experiment-tree key: a --config's ``scenario:`` and ``seed:`` are this command's
#: (scripts.config.ROOT_BINDINGS, written out: this module registers without importing the tree)
CONFIG_BINDINGS = {"scenario": ("scenario", None), "seed": ("seed", None)}


def run(args: argparse.Namespace) -> int:
    _check(args)
    backend = _env_controller_backend(args)
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError:
        raise UserError("stable-baselines3 is not installed; install the rl extra: pip install -e .[rl]") from None
    import gymnasium as gym
    import torch
    from gymnasium.wrappers import RecordEpisodeStatistics

    import envs  # noqa: F401  (registers the envs)
    from common.atomic import write_atomic
    from envs.gym.go2_env import MAX_EPISODE_STEPS
    from scripts.errors import load_scenario_arg
    from scripts.io import write_json_atomic

    torch.set_num_threads(1)
    load_scenario_arg(args.scenario)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kwargs = {"scenario": args.scenario, "start_xy_noise_m": args.start_noise, "controller_backend": backend}
    if args.env == "Go2TerrainMap-v0":
        kwargs["model_path"] = args.model
    max_steps = MAX_EPISODE_STEPS if args.max_episode_s is None else max(1, round(args.max_episode_s / 0.1))
    env = RecordEpisodeStatistics(gym.make(args.env, max_episode_steps=max_steps, **kwargs))

    episodes: list[dict] = []

    class _Episodes(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals.get("infos", []):
                ep = info.get("episode")
                if ep is not None:
                    episodes.append(
                        {
                            "end_step": int(self.num_timesteps),
                            "return": float(ep["r"]),
                            "length": int(ep["l"]),
                            "is_success": bool(info.get("is_success", False)),
                            "fallen": bool(info.get("fallen", False)),
                            "e_bad_pct": float(info.get("e_bad_pct", 0.0)),
                            "path_length_m": float(info.get("path_length_m", 0.0)),
                        }
                    )
            return True

    n_steps = args.n_steps or min(2048, args.steps)
    batch = min(args.batch_size, n_steps)
    model = PPO(
        "MultiInputPolicy",
        env,
        n_steps=n_steps,
        batch_size=batch,
        n_epochs=args.epochs,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=_Episodes(), progress_bar=False)
    wall = time.perf_counter() - t0
    write_atomic(out / "policy.zip", model.save)  # SB3 writes the zip into the open temporary file
    env.close()
    write_json_atomic(out / "episodes.json", episodes)
    _plot(episodes, out / "learning_curve.png", f"PPO on {args.env} ({args.scenario})")
    summary = {
        "env": args.env,
        "scenario": args.scenario,
        "steps": int(model.num_timesteps),
        "requested_steps": args.steps,
        "n_steps": n_steps,
        "batch_size": batch,
        "epochs": args.epochs,
        "seed": args.seed,
        "episodes": len(episodes),
        "successes": sum(e["is_success"] for e in episodes),
        "falls": sum(e["fallen"] for e in episodes),
        "mean_return": (sum(e["return"] for e in episodes) / len(episodes)) if episodes else None,
        "wall_s": round(wall, 2),
        "env_steps_per_s": round(model.num_timesteps / wall, 2),
        "files": ["policy.zip", "learning_curve.png", "episodes.json", "summary.json"],
    }
    write_json_atomic(out / "summary.json", summary)
    print(f"trained {summary['steps']} steps in {wall:.1f} s, {len(episodes)} episodes; wrote {out}")
    return 0
