"""Campaign of navigation trials on unseen terrain: chains of trials that carry what was learned.

Example::

    go2trav campaign --scenario novel_sim --model runs/train/model.pt \\
        --methods offline,clp,replay,naive,oracle --trials 10 --seeds 0-2 \\
        --retention-scenario paper_sim --retention-trials 3 --workers 2 --out runs/campaign

For each (method, seed) the trials run in sequence, a chain. The learned methods ``clp``
and ``replay`` carry their continual learner from one trial to the next (deployed model,
replay memory, recent buffers, descriptor index, gate counters, RNG state:
:mod:`traversability.continual.checkpoint`); ``offline`` keeps the trained model; ``naive``
(tau = 1) and ``oracle`` (ground truth) are references. The map is rebuilt from scratch in
every trial, so any improvement comes from the learned model alone. After its last trial
each method runs ``--retention-trials`` trials on ``--retention-scenario`` with its final
model, frozen (navigation after adaptation). Chains run side by side (``--workers``, a
process pool, or Ray tasks with ``--backend ray``).

Each finished trial writes ``OUT/state/<method>_seed<s>/trial_<k>/`` atomically (a
temporary folder renamed into place): its result and, for clp / replay, the learner state
after it. ``--resume`` (same flags, same ``--out``) continues an interrupted campaign from
the last finished trial of each chain; a folder of another campaign is refused.

Writes ``OUT/trials.jsonl`` (one line per trial, retention included), ``OUT/summary.json``
(per method: ``per_trial`` rows, early = trials 1-2 and late = the last 3 E_bad and L as
mean and 95 % CI over seeds, success rate, promotions per seed, ``retention``),
``OUT/campaign.png`` (E_bad and L against the trial, bands over seeds),
``OUT/paths.png`` (first and last trial of each method on the ground truth),
``OUT/report.md`` and ``OUT/campaign.json`` (what ``--resume`` checks).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from scripts.argcheck import parse_seeds
from scripts.closed_loop_methods import LEARNED
from scripts.pool import add_parallel_arguments
from scripts.trials import CONFIG_BINDINGS as TRIAL_BINDINGS
from scripts.trials import _methods, add_trial_loop_arguments

CARRIED = ("clp", "replay")  # methods whose learner state goes from trial to trial
STATE = "state"
IDENTITY = "campaign.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default="novel_sim", help="built-in name or scenario YAML path of the trials")
    parser.add_argument("--model", default=None, help="model.pt of a `go2trav train` run (learned methods)")
    parser.add_argument(
        "--methods",
        default="offline,clp,replay,naive,oracle",
        help="comma-separated subset of offline,clp,replay,naive,oracle",
    )
    parser.add_argument("--trials", type=int, default=10, help="trials per chain (method, seed), run in sequence")
    parser.add_argument("--seeds", default="0-2", help="seeds, one chain per method and seed: 'A-B' or 'A,B,C'")
    parser.add_argument(
        "--retention-scenario",
        default=None,
        help="after the last trial, each method's final model runs trials here (default: none)",
    )
    parser.add_argument("--retention-trials", type=int, default=3, help="retention trials per chain")
    add_parallel_arguments(parser, "chains (method, seed)")
    add_trial_loop_arguments(parser)
    parser.add_argument(
        "--resume", action="store_true", help="continue the interrupted campaign in --out from its last finished trials"
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--out", required=True, help="output folder")


#: flag dest -> (experiment-tree key(s), converter): `--config` YAML and these flags set the same keys;
#: the per-trial flags bind as in `go2trav trials`, the chain's own ones to the tree's `campaign:`
CONFIG_BINDINGS = {
    **{k: v for k, v in TRIAL_BINDINGS.items() if k not in ("seed", "methods", "trials")},
    "methods": ("campaign.methods", _methods),
    "trials": ("campaign.trials", None),
    "seeds": ("campaign.seeds", parse_seeds),
    "retention_scenario": ("campaign.retention_scenario", None),
    "retention_trials": ("campaign.retention_trials", None),
}


# ------------------------------------------------------------------ one trial of a chain (runs in a worker)


@dataclass(frozen=True)
class ChainTask:
    """One trial of one chain (picklable): ``phase`` "campaign" (trial 1..N) or "retention" (1..R)."""

    method: str
    seed: int
    trial: int
    phase: str
    spec: object  # scripts.closed_loop.TrialSpec
    chain_dir: str
    continual: object = None  # the calibrated ContinualConfig of trial 1 (clp / replay)

    @property
    def folder(self) -> Path:
        return Path(self.chain_dir) / f"{'trial' if self.phase == 'campaign' else 'retention'}_{self.trial}"


#: what each trial's result keeps of a candidate's event (ContinualLearner.events)
CANDIDATE_KEYS = (
    "update",
    "candidate",
    "reason",
    "J_rec_cur",
    "J_rec_cand",
    "J_anc_cur",
    "J_anc_cand",
    "anchor_limit",
    "J_anc_by_indicator_cur",
    "J_anc_by_indicator_cand",
)


def chain_name(method: str, seed: int) -> str:
    return f"{method}_seed{seed}"


def _carried_learner(task: ChainTask):
    """The chain's learner: new for trial 1 (as a trial's, with the campaign's one calibrated
    config), else restored from the previous trial's folder."""
    from dataclasses import replace

    from scripts.closed_loop import learner_sets
    from traversability.continual.checkpoint import load_learner_state
    from traversability.continual.learner import ContinualLearner
    from traversability.learning.regressor import TraversabilityModel

    spec = task.spec
    anchor, sets = learner_sets(spec.model_path)
    if task.trial == 1:
        cfg = replace(task.continual, variant=spec.method, mode="inline", seed=spec.seed * 1000 + spec.trial)
        return ContinualLearner(TraversabilityModel.load(spec.model_path), anchor, cfg, **sets)
    return load_learner_state(Path(task.chain_dir) / f"trial_{task.trial - 1}", anchor, **sets)


def calibrated_continual(exp, out: Path):
    """The experiment's ContinualConfig with the candidate lr calibrated once for the campaign (as
    ``go2trav trials`` does per trial: :mod:`traversability.continual.lr_calibration`), kept in
    ``OUT/state/continual.json`` so that a resumed campaign uses the same one."""
    from scripts.closed_loop import _calibrated_continual
    from scripts.io import write_json_atomic
    from traversability.continual.config import ContinualConfig

    path = out / STATE / "continual.json"
    if path.is_file():
        return ContinualConfig.from_dict(json.loads(path.read_text()))
    cfg = _calibrated_continual(exp.trials.model, exp.continual)
    write_json_atomic(path, cfg.to_dict())
    return cfg


def run_chain_trial(task: ChainTask) -> dict:
    """Run one trial of a chain and write its folder atomically (result, and learner state after it)."""
    from common.atomic import fsync_dir
    from scripts.closed_loop import run_trial
    from scripts.io import write_json_atomic
    from traversability.continual.checkpoint import save_learner_state

    learner = _carried_learner(task) if task.phase == "campaign" and task.method in CARRIED else None
    before = dict(learner.counts) if learner is not None else {}
    n_events = len(learner.events) if learner is not None else 0
    r = run_trial(task.spec, learner)
    r.pop("_tau", None)
    r.pop("spec", None)  # campaign.json holds the configuration
    r.pop("traceback", None)
    after = dict(learner.counts) if learner is not None else {}
    promoted = after.get("promoted", 0) - before.get("promoted", 0)
    r.update(
        {
            "method": task.method,
            "trial": task.trial,
            "seed": task.seed,
            "phase": task.phase,
            "promoted": promoted,
            "gate_rejected": after.get("updates", 0) - before.get("updates", 0) - promoted,
        }
    )
    if learner is not None:  # every candidate judged in this trial: its gate objectives and decision
        r["candidates"] = [{k: e.get(k) for k in CANDIDATE_KEYS} for e in learner.events[n_events:]]
    final, tmp = task.folder, task.folder.with_name(f".{task.folder.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    if learner is not None:
        save_learner_state(learner, tmp)
    write_json_atomic(tmp / "result.json", r)
    shutil.rmtree(final, ignore_errors=True)
    os.rename(tmp, final)
    fsync_dir(final.parent)
    return r


# ------------------------------------------------------------------ the campaign (main process)


def _content_sha256(path_or_name: str | None, scenario: bool = True) -> str | None:
    """SHA-256 of a scenario's YAML text (a built-in's own, by name) or of a model file's bytes."""
    import hashlib

    from envs.world.scenario import scenario_text

    if not path_or_name or not (scenario or Path(path_or_name).is_file()):
        return None
    data = scenario_text(path_or_name)[0].encode() if scenario else Path(path_or_name).read_bytes()
    return hashlib.sha256(data).hexdigest()


def identity(exp) -> dict:
    """What makes two runs the same campaign (``--resume`` refuses another): every tree key but
    the parallelism (workers, backend) and the flags' record, and the contents of the model and
    scenario files (``inputs_sha256``: a file replaced at the same path is another campaign)."""
    from common.config import config_to_dict

    tree = config_to_dict(exp)
    tree.pop("args", None)
    for k in ("workers", "backend"):
        tree["trials"].pop(k, None)
    tree["inputs_sha256"] = {
        "trials.model": _content_sha256(exp.trials.model, scenario=False),
        "scenario": _content_sha256(exp.scenario),
        "campaign.retention_scenario": _content_sha256(exp.campaign.retention_scenario),
    }
    return tree


def _check_resume(out: Path, ident: dict) -> None:
    from scripts.errors import UserError

    path = out / IDENTITY
    if not path.is_file():
        raise UserError(f"--resume {str(out)!r}: holds no campaign ({IDENTITY} is missing)")
    old = json.loads(path.read_text())
    if "inputs_sha256" not in old:  # a campaign begun before the file contents were recorded
        ident = {k: v for k, v in ident.items() if k != "inputs_sha256"}

    def first_difference(a, b, prefix=""):
        for k in sorted(set(a) | set(b), key=lambda k: (k != "scenario", k)):  # the scenario first
            x, y = a.get(k), b.get(k)
            if isinstance(x, dict) and isinstance(y, dict):
                d = first_difference(x, y, f"{prefix}{k}.")
                if d:
                    return d
            elif x != y:
                return f"{prefix}{k}", x, y
        return None

    d = first_difference(old, ident)
    if d:
        raise UserError(
            f"--resume {str(out)!r}: holds another campaign ({d[0]} {d[1]!r} there, {d[2]!r} now); "
            "give the same flags or a new --out"
        )


def _finished(chain_dir: Path, phase: str) -> list[dict]:
    """Results of the finished trials of one phase of a chain, trial 1.. without gaps."""
    rows, k = [], 1
    prefix = "trial" if phase == "campaign" else "retention"
    while (chain_dir / f"{prefix}_{k}" / "result.json").is_file():
        rows.append(json.loads((chain_dir / f"{prefix}_{k}" / "result.json").read_text()))
        k += 1
    return rows


def run_campaign(exp, out: Path, resume: bool = False, progress: bool = True) -> dict:
    """Run (or resume) the campaign of ``exp`` into ``out`` and write every output; returns the summary."""
    from dataclasses import replace

    from tqdm import tqdm

    from scripts.campaign_report import write_outputs
    from scripts.closed_loop import TrialSpec
    from scripts.config import override
    from scripts.io import write_json_atomic
    from scripts.pool import run_tasks

    cc, tc = exp.campaign, exp.trials
    t0 = time.perf_counter()  # the wall time reported includes the lr calibration
    ident = identity(exp)
    if resume:
        _check_resume(out, ident)
    else:
        out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(out / IDENTITY, ident)
    model = tc.model
    n, n_ret = cc.trials, cc.retention_trials if cc.retention_scenario else 0
    exp_seed = {s: override(exp, {"seed": s}) for s in cc.seeds}
    exp_ret = {s: override(e, {"scenario": cc.retention_scenario}) for s, e in exp_seed.items()} if n_ret else {}

    def task(method: str, seed: int, phase: str, k: int) -> ChainTask:
        chain_dir = out / STATE / chain_name(method, seed)
        if phase == "campaign":
            spec = TrialSpec(method, k, model if method in LEARNED else None, exp_seed[seed])
        else:  # the chain's final model, frozen, on the retention world
            final = chain_dir / f"trial_{n}" / "deployed.pt" if method in CARRIED else model
            spec = TrialSpec("offline" if method in LEARNED else method, k, str(final) if final else None)
            spec = replace(spec, experiment=exp_ret[seed])
        return ChainTask(method, seed, k, phase, spec, str(chain_dir), continual if method in CARRIED else None)

    def follow_ups(method: str, seed: int, done: int, done_ret: int) -> list[ChainTask]:
        if done < n:
            return [task(method, seed, "campaign", done + 1)]
        return [task(method, seed, "retention", j) for j in range(done_ret + 1, n_ret + 1)]

    continual = calibrated_continual(exp, out) if set(cc.methods) & set(CARRIED) else None
    results: list[dict] = []
    pending: list[ChainTask] = []
    for m in cc.methods:
        for s in cc.seeds:
            chain_dir = out / STATE / chain_name(m, s)
            rows = _finished(chain_dir, "campaign") if resume else []
            ret = _finished(chain_dir, "retention") if resume and len(rows) == n else []
            results += rows[:n] + ret[:n_ret]
            pending += follow_ups(m, s, min(len(rows), n), min(len(ret), n_ret))
    jsonl = out / "trials.jsonl"
    jsonl.write_text("".join(json.dumps(r) + "\n" for r in results))
    total = len(cc.methods) * len(cc.seeds) * (n + n_ret)
    bar = tqdm(total=total, initial=len(results), unit="trial", desc="campaign", disable=None if progress else True)

    def on_result(r: dict) -> list[ChainTask]:
        results.append(r)
        with jsonl.open("a") as fh:
            fh.write(json.dumps(r) + "\n")
        bar.update(1)
        bar.set_postfix_str(f"{r['method']} s{r['seed']} {r['phase'][:3]}#{r['trial']}: {r.get('reason')}")
        if r["phase"] == "campaign" and r["trial"] < n:
            return [task(r["method"], r["seed"], "campaign", r["trial"] + 1)]
        nxt = follow_ups(r["method"], r["seed"], n, 0) if r["phase"] == "campaign" else []
        mine = [x for x in results if x["method"] == r["method"] and x["seed"] == r["seed"]]
        if not nxt and len(mine) == n + n_ret:  # a whole chain is done: outputs so far, for a look meanwhile
            write_outputs(out, exp, results, wall_s=time.perf_counter() - t0)
        return nxt

    try:
        run_tasks(run_chain_trial, pending, tc.workers, tc.backend, on_result)
    finally:
        bar.close()
    return write_outputs(out, exp, results, wall_s=time.perf_counter() - t0)


def run(args: argparse.Namespace) -> int:
    from scripts.config import ExperimentConfig, override
    from scripts.errors import UserError

    exp = getattr(args, "experiment", None) or ExperimentConfig()
    cc, tc = exp.campaign, exp.trials  # methods known and distinct: CampaignConfig checks them
    if any(m in LEARNED for m in cc.methods) and (not tc.model or not Path(tc.model).is_file()):
        raise UserError(f"--model {tc.model!r} does not exist; the learned methods need a model.pt of `go2trav train`")
    if tc.model:
        exp = override(exp, {"trials.model": str(Path(tc.model).resolve())})
    args.experiment = exp
    out = Path(args.out)
    summary = run_campaign(exp, out, resume=args.resume, progress=not args.no_progress)
    for m, s in summary["methods"].items():

        def f(key):
            v = s[key]["mean"]
            return "n/a" if v is None else f"{v:.2f}"

        print(
            f"{m:>8s}: E_bad early {f('early_e_bad_pct')} % -> late {f('late_e_bad_pct')} %, "
            f"L early {f('early_path_length_m')} -> late {f('late_path_length_m')} m, "
            f"success {s['success_rate']:.0%}, promoted per seed {s['promotions_per_seed']}"
        )
    print(
        f"wrote {out}/summary.json, report.md, campaign.png, paths.png, trials.jsonl, state/ "
        f"(wall {summary['wall_s'] / 60:.1f} min)"
    )
    return 0
