"""One experiment configuration tree, loadable from one YAML with ``--config`` on every command.

:class:`ExperimentConfig` composes the frozen configuration dataclasses of the packages
(``map``: :class:`~traversability.mapping.gridmap.GridMapConfig`, ``costmap``:
:class:`~planning.costmap.CostmapConfig`, ``navigator``: :class:`~planning.navigator.NavigatorConfig`,
``continual``: :class:`~traversability.continual.config.ContinualConfig`, ``trials``: :class:`TrialsConfig`,
``campaign``: :class:`CampaignConfig`, ``controller``: :class:`~envs.go2.controller_config.ControllerConfig`, the
trot controller of every command that walks the robot, ``backend`` included; ``contacts``:
:class:`~traversability.contacts.config.ContactTrackerConfig`, the contact tracker of those
commands, its GRF estimate's ``grf.backend`` included);
each value has its default in exactly one of them. A YAML file holds any part of the tree
(nested mappings; keys left out keep their defaults) and, under ``args:``, values of the
command's own flags by their argparse name.

Precedence, lowest first: a flag's argparse default, the YAML (``args:`` then tree keys bound
to that flag), a flag given on the command line. Every command that writes a run folder
(``--out``) also writes ``config.yaml`` there: the command, its resolved tree and its flags
(but not ``--out``), so ``go2trav CMD --config RUN/config.yaml --out NEW`` reruns it.

Validation is pydantic's (``TypeAdapter`` over the dataclasses: it coerces YAML's text numbers
and reports the path of the bad key); an unknown key is refused by name before that. Errors
are one line naming the key and the value (:class:`scripts.errors.UserError`, exit 2).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from common.config import ConfigMixin, config_to_dict
from envs.go2.controller_config import ControllerConfig
from planning.costmap import CostmapConfig
from planning.navigator import NavigatorConfig
from planning.primitives import check_turning_radius
from scripts.config_ranges import tree_number_problem
from scripts.errors import UserError
from scripts.pool import BACKENDS
from traversability.contacts.config import ContactTrackerConfig
from traversability.continual.config import ContinualConfig
from traversability.mapping.gridmap import GridMapConfig

#: the navigation costmap of `plan` and `trials`: unknown cells at half cost, costs inflated by 0.2 m
#: (keeps a Go2's feet, about 0.19 m either side of its centre line, off costly ground)
TRIAL_COSTMAP = CostmapConfig(unknown_cost=0.5, cost_inflation_m=0.2)
CONFIG_FILE = "config.yaml"


@dataclass(frozen=True)
class TrialsConfig(ConfigMixin):
    """The trial sweep and the per-trial loop settings that belong to no package."""

    methods: tuple[str, ...] = ("offline", "clp", "naive", "oracle")
    trials: int = 5
    model: str | None = None
    workers: int = 1
    backend: str = "process"
    max_time_s: float = 180.0
    start_jitter_m: float = 0.05  # per-trial start perturbation (seeded); 0 = identical starts
    start_jitter_rad: float = 0.05
    command_hz: float = 10.0
    record_path_every_s: float = 0.5
    #: pre-touchdown views of the touchdown cell paired with each contact for the continual
    #: learner (``PipelineConfig.association_views``): 1 is the paper's rule (the newest view);
    #: ``collect --views N`` builds the offline data the same way
    association_views: int = 1

    def __post_init__(self) -> None:
        _check_methods("TrialsConfig", self.methods)
        if self.backend not in BACKENDS:
            raise ValueError(f"TrialsConfig.backend must be one of {BACKENDS}, got {self.backend!r}")


def _check_methods(owner: str, methods: Sequence[str]) -> None:
    """A non-empty list of distinct closed-loop methods (``scripts.closed_loop_methods``)."""
    from scripts.closed_loop_methods import METHODS, methods_problem

    if methods_problem(methods) is not None:
        raise ValueError(f"{owner}.methods must name distinct methods of {list(METHODS)}, got {list(methods)}")


@dataclass(frozen=True)
class CampaignConfig(ConfigMixin):
    """``go2trav campaign``: chains of trials per (method, seed) and the retention trials after them
    (the model, workers, backend and per-trial settings come from :class:`TrialsConfig`)."""

    methods: tuple[str, ...] = ("offline", "clp", "replay", "naive", "oracle")
    trials: int = 10
    seeds: tuple[int, ...] = (0, 1, 2)
    retention_scenario: str | None = None
    retention_trials: int = 3

    def __post_init__(self) -> None:
        _check_methods("CampaignConfig", self.methods)
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"CampaignConfig.seeds must be distinct and at least one, got {list(self.seeds)}")


@dataclass(frozen=True)
class ExperimentConfig(ConfigMixin):
    """The whole experiment: scenario, seed and every package's configuration."""

    scenario: str = "paper_sim"
    seed: int = 0
    map: GridMapConfig = GridMapConfig()
    costmap: CostmapConfig = TRIAL_COSTMAP
    navigator: NavigatorConfig = NavigatorConfig()
    continual: ContinualConfig = ContinualConfig()
    trials: TrialsConfig = TrialsConfig()
    campaign: CampaignConfig = CampaignConfig()
    controller: ControllerConfig = ControllerConfig()
    contacts: ContactTrackerConfig = ContactTrackerConfig()
    args: dict = field(default_factory=dict)  # the command's flags (argparse dest -> value)


def experiment_part(args: argparse.Namespace, name: str):
    """The tree's section ``name`` for a command's parsed ``args`` (its default when a caller
    built the namespace without the CLI, which sets ``args.experiment``)."""
    exp = getattr(args, "experiment", None)
    return getattr(exp if exp is not None else ExperimentConfig(), name)


def experiment_scenario(args: argparse.Namespace) -> str:
    """The scenario a command runs in: the tree's ``scenario`` (``--scenario`` when given, else a
    ``--config``'s, else ``--scenario``'s default); ``args.scenario`` when a caller built the
    namespace without the CLI."""
    exp = getattr(args, "experiment", None)
    return exp.scenario if exp is not None else args.scenario


def experiment_controller(args: argparse.Namespace) -> ControllerConfig:
    """The tree's ``controller`` for a command's parsed ``args``."""
    return experiment_part(args, "controller")


def experiment_contacts(args: argparse.Namespace) -> ContactTrackerConfig:
    """The tree's ``contacts`` (the contact tracker) for a command's parsed ``args``."""
    return experiment_part(args, "contacts")


_TREE_KEYS = tuple(f.name for f in dataclasses.fields(ExperimentConfig) if f.name != "args")


def _check_keys(default: Any, data: Mapping[str, Any], prefix: str = "") -> None:
    """Refuse an unknown key by its dotted name, listing the known ones."""
    known = {f.name: f for f in dataclasses.fields(default)}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key not in known:
            raise UserError(f"--config key {name!r} is unknown; known keys: {sorted(known)}")
        sub = getattr(default, key)
        if dataclasses.is_dataclass(sub) and isinstance(value, Mapping):
            _check_keys(sub, value, f"{name}.")
        elif dataclasses.is_dataclass(sub):
            raise UserError(f"--config key {name!r} must be a mapping, got {value!r}")


def _merge(base: dict, data: Mapping[str, Any]) -> dict:
    out = dict(base)
    for k, v in data.items():
        out[k] = _merge(out[k], v) if isinstance(out.get(k), dict) and isinstance(v, Mapping) and k != "args" else v
    return out


@functools.lru_cache(maxsize=1)
def _tree_adapter():
    """pydantic's validator of the tree, built once per process (building it takes longer than a validation)."""
    from pydantic import TypeAdapter

    return TypeAdapter(ExperimentConfig)


def build_experiment(data: Mapping[str, Any] | None = None, base: ExperimentConfig | None = None) -> ExperimentConfig:
    """The validated tree: ``base`` (default: all defaults) overridden by the nested mapping ``data``."""
    from pydantic import ValidationError

    base = base if base is not None else ExperimentConfig()
    data = dict(data or {})
    _check_keys(base, data)
    merged = _merge(config_to_dict(base), data)
    try:
        exp = _tree_adapter().validate_python(merged)
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(p) for p in err["loc"])
        value = err.get("input")
        if err.get("type") == "value_error":  # a dataclass's own check, which names its key
            raise UserError(f"--config key {key!r}: {err['msg'].removeprefix('Value error, ')}") from None
        raise UserError(f"--config key {key!r}: {err['msg']}, got {value!r}") from None
    problem = tree_number_problem({k: v for k, v in config_to_dict(exp).items() if k != "args"})
    if problem is not None:
        key, value, rule = problem
        raise UserError(f"--config key {key!r}: {rule}, got {value!r}")
    try:  # across sections: the closed loop's primitives are generated on the map's grid
        check_turning_radius(exp.navigator.turning_radius_m, exp.map.resolution_m)
    except ValueError as exc:
        raise UserError(f"--config key 'navigator.turning_radius_m': {exc} (map.resolution_m)") from None
    return exp


def override(exp: ExperimentConfig, values: Mapping[str, Any]) -> ExperimentConfig:
    """``exp`` with dotted keys (``"costmap.lethal_tau"``) set to ``values``."""
    nested: dict = {}
    for dotted, v in values.items():
        d = nested
        *head, last = dotted.split(".")
        for h in head:
            d = d.setdefault(h, {})
        d[last] = v
    return build_experiment(nested, exp)


def load_yaml(path: str | Path) -> dict:
    import yaml

    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except OSError as exc:
        raise UserError(f"--config {str(path)!r}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise UserError(f"--config {str(path)!r} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise UserError(f"--config {str(path)!r} must hold a mapping, got {type(data).__name__}")
    return data


def is_experiment_file(data: Mapping[str, Any]) -> bool:
    """A written ``config.yaml`` names its command; a hand-written tree has only tree keys."""
    return "command" in data or (bool(data) and set(data) <= set(_TREE_KEYS) | {"args"})


# ------------------------------------------------------------------ the CLI side (used by scripts.cli)


def split_config_argv(argv: Sequence[str]) -> tuple[list[str], str | None]:
    """Remove ``--config PATH`` / ``--config=PATH`` from ``argv``; returns (rest, PATH or None)."""
    rest, path, it = [], None, iter(argv)
    for a in it:
        if a == "--config":
            path = next(it, None)
            if path is None:
                raise UserError("--config needs a YAML path")
        elif a.startswith("--config="):
            path = a.split("=", 1)[1]
        else:
            rest.append(a)
    if path is not None and not path.strip():
        raise UserError("argument --config: must not be empty")  # as every other flag (scripts.argcheck.CliParser)
    return rest, path


def apply_file_args(parser: argparse.ArgumentParser, command: str, data: Mapping[str, Any]) -> None:
    """Make the file's ``args:`` the defaults of the command's flags (a flag given still wins)."""
    if "command" in data and data["command"] != command:
        raise UserError(f"--config was written by `go2trav {data['command']}`, not `{command}`")
    file_args = data.get("args") or {}
    if not isinstance(file_args, Mapping):
        raise UserError(f"--config key 'args' must be a mapping of flags, got {file_args!r}")
    actions = {a.dest: a for a in parser._actions}
    unknown = sorted(set(file_args) - set(actions))
    if unknown:
        raise UserError(f"config args {unknown} are not flags of `go2trav {command}`")
    for dest, value in file_args.items():
        act = actions[dest]
        if isinstance(value, str) and not value.strip():  # as on the command line (argcheck.CliParser)
            raise UserError(
                f"--config key 'args.{dest}' ({act.option_strings[-1] if act.option_strings else dest}): must not be empty"
            )
        act.default = tuple(value) if isinstance(value, list) and act.nargs not in (None, "?") else value
        act.required = False
    given = {dest for dest, v in file_args.items() if v not in (None, False)}
    for group in parser._mutually_exclusive_groups:
        if any(a.dest in given for a in group._group_actions):
            group.required = False


def explicit_dests(parser: argparse.ArgumentParser, argv: Sequence[str]) -> set[str]:
    """The dests of the flags given on the command line (not their defaults)."""
    saved = [(a, a.default, a.required) for a in parser._actions]
    groups = [(g, g.required) for g in parser._mutually_exclusive_groups]
    try:
        for a in parser._actions:
            a.default, a.required = argparse.SUPPRESS, False
        for g, _ in groups:
            g.required = False
        ns, _ = parser.parse_known_args(list(argv))
    finally:
        for a, d, r in saved:
            a.default, a.required = d, r
        for g, r in groups:
            g.required = r
    return set(vars(ns))


#: command -> the root keys its run config.yaml recorded as the tree's defaults, beside the values
#: used in ``args:``, before it bound them (scenario: 45b8715; seed: the commit after)
BOUND_LATE: dict[str, tuple[str, ...]] = {
    "collect": ("scenario", "seed"),
    "walk": ("scenario", "seed"),
    "world": ("scenario",),
    "rl": ("scenario", "seed"),
    "map": ("seed",),
}


def run_file_tree(command: str, file_tree: Mapping[str, Any]) -> dict[str, Any]:
    """``file_tree`` with an older run config.yaml's root keys mended: for :data:`BOUND_LATE`,
    the tree held its default, not the value used, which the file's ``args`` hold (these commands
    now record the same value in both, so a newer file is unchanged)."""
    used = file_tree.get("args")
    tree = dict(file_tree)
    if isinstance(used, Mapping):
        for key in BOUND_LATE.get(command, ()):
            if used.get(key) is not None and tree.get(key) != used[key]:
                tree[key] = used[key]
    return tree


#: the tree's root keys as flags of the same name: a command binding them runs in its tree's world and seed
ROOT_BINDINGS: dict[str, tuple[str, None]] = {"scenario": ("scenario", None), "seed": ("seed", None)}


def record_root_keys(args: argparse.Namespace, bindings: Mapping[str, Any]) -> None:
    """Set ``args.scenario`` and ``args.seed`` to the resolved tree's where the command binds them:
    the command reads them there, and its config.yaml's ``args:`` then agree with its tree."""
    for dest, value in (("scenario", experiment_scenario), ("seed", experiment_seed)):
        if bindings.get(dest) == ROOT_BINDINGS[dest]:
            setattr(args, dest, value(args))


def experiment_seed(args: argparse.Namespace) -> int:
    """The seed a command draws from: the tree's ``seed`` (``--seed`` when given, else a
    ``--config``'s, else ``--seed``'s default); ``args.seed`` without the CLI's tree."""
    exp = getattr(args, "experiment", None)
    return exp.seed if exp is not None else args.seed


def resolve(
    args: argparse.Namespace, bindings: Mapping[str, Any], explicit: set[str], file_tree: Mapping[str, Any]
) -> ExperimentConfig:
    """The tree for one command: file tree keys, then each bound flag (``bindings``: dest ->
    (dotted key(s), converter)) unless the file sets that key and the flag was not given."""
    exp = build_experiment({k: v for k, v in file_tree.items() if k not in ("command", "args")})
    values: dict[str, Any] = {}
    for dest, (keys, convert) in bindings.items():
        keys = (keys,) if isinstance(keys, str) else tuple(keys)
        in_file = all(_has(file_tree, k) for k in keys)
        if dest in explicit or not in_file:
            v = convert(getattr(args, dest)) if convert is not None else getattr(args, dest)
            vs = (v,) if len(keys) == 1 else tuple(v)
            values.update(zip(keys, vs))
    return override(exp, values) if values else exp


def _has(tree: Mapping[str, Any], dotted: str) -> bool:
    d: Any = tree
    for part in dotted.split("."):
        if not isinstance(d, Mapping) or part not in d:
            return False
        d = d[part]
    return True


def _plain(v: Any) -> Any:
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def write_run_config(out: str | Path, command: str, args: argparse.Namespace, exp: ExperimentConfig) -> Path:
    """Write ``OUT/config.yaml``: the command, the resolved tree and the flags (all but ``--out``)."""
    import yaml

    from common.atomic import write_text_atomic

    flags = {
        k: _plain(v)
        for k, v in sorted(vars(args).items())
        if not k.startswith("_") and k not in ("out", "command", "experiment")
    }
    tree = {k: v for k, v in config_to_dict(exp).items() if k != "args"}
    doc = {"command": command, **tree, "args": flags}
    return write_text_atomic(Path(out) / CONFIG_FILE, yaml.safe_dump(doc, sort_keys=False))
