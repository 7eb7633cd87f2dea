"""Benchmark a component beside its ceiling or baseline, in one run.

Components register in :data:`COMPONENTS` as ``name -> "module:function"``; the
function takes the parsed arguments and returns a JSON-serialisable dict. With
no component named, every registered component runs. ``speed`` runs the components
that carry issue 22's targets (:mod:`scripts.bench_targets`) and writes the target
table beside the JSON file (``FILE.md``). Every component's dict gains ``machine_load``, and
the run's ``machine`` gains ``load``: the steal time and the other processes' CPU time while
it ran (:mod:`scripts.machine_load`), so a reader can tell a figure from an idle machine from
one measured beside other jobs.

Example::

    go2trav bench world --out runs/bench_world.json
    go2trav bench speed --repeats 3 --out runs/bench_speed.json
"""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

from scripts.bench_targets import SPEED_COMPONENTS, speed_targets, targets_markdown
from scripts.config import experiment_contacts, experiment_controller
from scripts.errors import UserError
from scripts.io import write_json_atomic, write_text_atomic
from scripts.machine_load import load_between, load_sample, load_summary
from scripts.platform_info import platform_record

#: component name -> "module:function" returning a dict of measurements
COMPONENTS: dict[str, str] = {
    "world": "scripts.bench_world:bench",
    "locomotion": "scripts.bench_locomotion:bench",
    "regressor": "scripts.bench_regressor:bench",
    "map": "scripts.bench_map:bench",
    "backbones": "scripts.bench_backbones:bench",
    "camera": "scripts.bench_camera:bench",
    "planning": "scripts.bench_planning:bench",
    "env": "scripts.bench_env:bench",
    "closed_loop": "scripts.bench_closed_loop:bench",
    "contacts": "scripts.bench_contacts:bench",
    "walk": "scripts.bench_walk:bench",
}
#: group name -> the components it runs, in order
GROUPS: dict[str, tuple[str, ...]] = {"speed": SPEED_COMPONENTS}
#: the components that walk the robot with ``--controller``'s controller (``locomotion`` walks both)
CONTROLLER_COMPONENTS: tuple[str, ...] = ("walk", "closed_loop", "env")


def component_names(component: str | None) -> list[str]:
    """The components ``go2trav bench COMPONENT`` runs: one, a group's, or (None) all."""
    if component is not None and component not in COMPONENTS and component not in GROUPS:
        raise UserError(f"component {component!r} is unknown; choose from {sorted(COMPONENTS)} or {sorted(GROUPS)}")
    if component in GROUPS:
        return list(GROUPS[component])
    return [component] if component else sorted(COMPONENTS)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "component", nargs="?", default=None, help=f"one of {sorted(COMPONENTS)}, or {sorted(GROUPS)}; all when omitted"
    )
    parser.add_argument("--out", required=True, help="JSON file to write")
    parser.add_argument("--repeats", type=int, default=5, help="timed repetitions per measurement")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, smaller problems")


def run(args: argparse.Namespace) -> int:
    names = component_names(args.component)
    results: dict[str, object] = {
        "controller": experiment_controller(args).backend,
        "grf_backend": experiment_contacts(args).grf.backend,
        # the machine: what else ran (``load``) and its float path (``float_path``: CPU, OS, Python
        # and library versions, BLAS/OpenMP runtimes; the record every run's platform.json holds)
        "machine": {},
        "components": {},
    }
    run_start = load_sample()
    for name in names:
        module_name, func_name = COMPONENTS[name].split(":")
        func = getattr(importlib.import_module(module_name), func_name)
        start = load_sample()
        out = func(args)
        out["machine_load"] = load_between(start, load_sample())  # was the machine otherwise idle?
        out["bench_wall_s"] = out["machine_load"]["wall_s"]
        results["components"][name] = out
        print(f"{name}: {json.dumps(out)}")
    load = results["machine"]["load"] = load_between(run_start, load_sample())  # type: ignore[index]
    results["machine"]["float_path"] = platform_record()  # type: ignore[index]  # after the components imported their libraries
    md = None
    if args.component in (None, "speed"):  # every target's component ran: the table
        results["targets"] = speed_targets(results["components"])
        table = targets_markdown(results["targets"])
        md = Path(args.out).with_suffix(".md")
        if md == Path(args.out):  # --out FILE.md: keep the JSON and the table apart
            md = md.with_name(md.name + ".targets.md")
        head = (
            f"# Issue 22 targets, `go2trav bench {args.component or ''}`\n\n"
            f"Controller of the {', '.join(f'`{c}`' for c in CONTROLLER_COMPONENTS[:-1])} and "
            f"`{CONTROLLER_COMPONENTS[-1]}` rows: "
            f"{results['controller']} (`--controller`); "
            f"the contact tracker's GRF estimate of the `walk` and `closed_loop` rows: {results['grf_backend']} "
            "(`contacts.grf.backend`).\n\n"
            f"The machine while it ran (`machine.load`): {load_summary(load)}.\n\n"
        )
        write_text_atomic(md, head + table)
        print(table, end="")
    write_json_atomic(args.out, results)
    print(f"machine while it ran: {load_summary(load)}")
    print(f"wrote {args.out}" + (f" and {md}" if md else ""))
    return 0
