"""Issue 22's speed targets, read from one ``go2trav bench speed`` run.

``go2trav bench speed --repeats 3 --out FILE.json`` runs the components that carry the
targets (``locomotion``, ``walk``, ``closed_loop``, ``planning``, ``env``) one after another
in one process, so every figure comes from the same run on the same machine state. Each
target below names the component and the figure it reads (medians over the repeats, wall
time: the run is meant for an otherwise idle machine), the bound, and whether it is met.
``bench`` writes the table into ``FILE.json`` (``targets``) and as Markdown into
``FILE.md``; ``python -m scripts.bench_targets FILE.json`` prints it again. Two rows have no bound: the
closed loop as a share of bare stepping and of controller-only walking in the same run (issue
22 asks for the loop as a ratio to its run's ceiling); their ``met`` is None, "no target" in the
tables. Given several
runs (``FILE1.json FILE2.json ...``, e.g. the same command repeated on one machine, whose
figures can move by a third from run to run on a shared VM), it prints each figure's median
over the runs, its range and every run's value, and judges the target on the median. With
``--by-controller`` it groups the runs by the controller they ran with (``bench speed
--controller reference|compiled``, recorded as ``controller`` in the file) and puts each
group's medians side by side.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from scripts.errors import run_entry_point
from scripts.machine_load import load_summary

#: the components of ``go2trav bench speed``, in the order they run
SPEED_COMPONENTS: tuple[str, ...] = ("locomotion", "walk", "closed_loop", "planning", "env")


@dataclass(frozen=True)
class SpeedTarget:
    """One row of issue 22's table: ``read`` takes the run's components and returns the figure.
    A row without a ``bound`` is a figure the issue asks to show beside the targets (a ratio to the
    ceiling measured in the same run), with no target of its own."""

    measure: str
    unit: str
    bound: Optional[float]
    at_least: bool  # True: the figure must be >= bound; False: <= bound
    read: Callable[[dict], Optional[float]]
    #: measured with the run's ``--controller`` (walk, closed loop, env); the other rows are not
    #: (``locomotion`` measures both controllers in every run, planning walks no robot)
    follows_controller: bool = False

    def met(self, value: float) -> Optional[bool]:
        """Whether ``value`` meets the bound; None for a row without one."""
        if self.bound is None:
            return None
        return value >= self.bound if self.at_least else value <= self.bound

    def verdict(self, value: float) -> str:
        """The table's ``met`` cell for ``value``: yes, **no**, or "no target"."""
        return _VERDICT[self.met(value)]

    @property
    def text(self) -> str:
        """The bound, e.g. ``>= 10``; "–" for a row without one."""
        if self.bound is None:
            return "–"
        return (">= " if self.at_least else "<= ") + f"{self.bound:g}"

    @property
    def cell(self) -> str:
        """The table's ``target`` cell: the bound with its unit, e.g. ``>= 10 x real time``."""
        return _target_cell(self.text, self.unit)


#: the tables' ``met`` cell of a measured figure: met, missed, or a row without a bound
_VERDICT = {True: "yes", False: "**no**", None: "no target"}


def _target_cell(text: str, unit: str) -> str:
    return text if text == "–" else f"{text} {unit}"


def _get(components: dict, *keys: str) -> Optional[float]:
    node = components
    for key in keys:
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return float(node) if isinstance(node, (int, float)) else None


def _pct(share: Optional[float]) -> Optional[float]:
    return None if share is None else 100.0 * share


def _walk_vs_bare(world: str, *backend: str) -> Callable[[dict], Optional[float]]:
    """``backend``: () for the reference (the world's top-level keys), ("compiled",) for the compiled one."""

    def read(c: dict) -> Optional[float]:
        walk = _get(c, "locomotion", world, *backend, "walk_rtf_median")
        bare = _get(c, "locomotion", world, *backend, "bare_step_rtf_median")
        return None if walk is None or not bare else 100.0 * walk / bare

    return read


def _walk_vs_own_physics(world: str, *backend: str) -> Callable[[dict], Optional[float]]:
    return lambda c: _pct(_get(c, "locomotion", world, *backend, "walk_vs_own_physics"))


def _closed_loop_vs_walk(c: dict) -> Optional[float]:
    """The closed loop's real-time factor over controller-only walking's, both from ``closed_loop``."""
    loop, walk = _get(c, "closed_loop", "closed_loop_rtf_median"), _get(c, "closed_loop", "walk_rtf_median")
    return None if loop is None or not walk else 100.0 * loop / walk


def _compiled_rows() -> tuple[SpeedTarget, ...]:
    """The walking rows again for the compiled controller (``locomotion``'s ``compiled`` keys)."""
    rows = []
    for world in ("flat", "paper_sim"):
        rows.append(
            SpeedTarget(
                f"compiled controller walking / bare stepping, {world} (`locomotion`, `compiled`)",
                "%",
                70.0,
                True,
                _walk_vs_bare(world, "compiled"),
            )
        )
    for world in ("flat", "paper_sim"):
        rows.append(
            SpeedTarget(
                f"compiled controller walking / its own physics, {world} (`locomotion`, `compiled.walk_vs_own_physics`)",
                "%",
                70.0,
                True,
                _walk_vs_own_physics(world, "compiled"),
            )
        )
    return tuple(rows)


#: Issue 22's table, plus (marked "its own physics") the walking target against the walk's own
#: physics: bare stepping from the walk's state steps a robot that has folded onto the ground,
#: about twice a walking step's physics (``scripts.bench_locomotion``), so the issue's ratio
#: flatters the controller. Same bound, the stricter ceiling. The four walking rows come once
#: more for the compiled controller (``envs.go2.compiled_controller``), measured in the same
#: run; the ``walk``, ``closed_loop`` and ``env`` rows use the run's ``--controller``.
TARGETS: tuple[SpeedTarget, ...] = (
    SpeedTarget("controller-only walking / bare stepping, flat (`locomotion`)", "%", 70.0, True, _walk_vs_bare("flat")),
    SpeedTarget(
        "controller-only walking / bare stepping, paper_sim (`locomotion`)", "%", 70.0, True, _walk_vs_bare("paper_sim")
    ),
    SpeedTarget(
        "controller-only walking / its own physics, flat (`locomotion`, `walk_vs_own_physics`)",
        "%",
        70.0,
        True,
        _walk_vs_own_physics("flat"),
    ),
    SpeedTarget(
        "controller-only walking / its own physics, paper_sim (`locomotion`, `walk_vs_own_physics`)",
        "%",
        70.0,
        True,
        _walk_vs_own_physics("paper_sim"),
    ),
    *_compiled_rows(),
    SpeedTarget(
        "`walk` command, quick, 0.5 m/s (`walk`)",
        "x real time",
        10.0,
        True,
        lambda c: _get(c, "walk", "walk_command_rtf_median"),
        True,
    ),
    SpeedTarget(
        "closed loop: camera 2 Hz, pipeline, map, replanning 1 Hz, paper_sim (`closed_loop`)",
        "x real time",
        6.0,
        True,
        lambda c: _get(c, "closed_loop", "closed_loop_rtf_median"),
        True,
    ),
    # issue 22, item 5: the closed loop as ratios to what the same run measured beside it
    SpeedTarget(
        "closed loop / bare stepping in the same run, paper_sim (`closed_loop`, `closed_loop_vs_bare`)",
        "%",
        None,
        True,
        lambda c: _pct(_get(c, "closed_loop", "closed_loop_vs_bare")),
        True,
    ),
    SpeedTarget(
        "closed loop / controller-only walking in the same run, paper_sim (`closed_loop`)",
        "%",
        None,
        True,
        _closed_loop_vs_walk,
        True,
    ),
    SpeedTarget(
        "closed loop: camera rendering + frame pipeline, share of the loop (`closed_loop`)",
        "%",
        25.0,
        False,
        lambda c: _pct(_get(c, "closed_loop", "perception_share_median")),
        True,
    ),
    SpeedTarget(
        "closed loop: replanning (costmap, planner, search), share of the loop (`closed_loop`)",
        "%",
        10.0,
        False,
        lambda c: _pct(_get(c, "closed_loop", "replanning_share_median")),
        True,
    ),
    SpeedTarget(
        "cold first plan, paper_sim oracle (`planning`, `plan_ms_cold`)",
        "ms",
        30.0,
        False,
        lambda c: _get(c, "planning", "lattice", "plan_ms_cold"),
    ),
    SpeedTarget(
        "warm replan, paper_sim oracle (`planning`, `plan_ms_median`)",
        "ms",
        15.0,
        False,
        lambda c: _get(c, "planning", "lattice", "plan_ms_median"),
    ),
    SpeedTarget(
        "cold plan, maze-like map (`planning`, `maze.plan_ms_cold`)",
        "ms",
        50.0,
        False,
        lambda c: _get(c, "planning", "maze", "plan_ms_cold"),
    ),
    SpeedTarget(
        "Gymnasium env without camera (`env`, `no_camera`)",
        "steps/s",
        150.0,
        True,
        lambda c: _get(c, "env", "no_camera", "steps_per_s_median"),
        True,
    ),
)


def speed_targets(components: dict) -> list[dict]:
    """Each target's figure from ``components`` (a bench run's), its bound and whether it is met
    (``met`` is None where the run lacks the component)."""
    rows = []
    for t in TARGETS:
        value = t.read(components)
        rows.append(
            {
                "measure": t.measure,
                "unit": t.unit,
                "target": t.text,
                "measured": None if value is None else round(value, 2),
                # unrounded: the tables judge and print from it (a rounded 5.997 would read 6)
                "value": value,
                "met": None if value is None else t.met(value),
            }
        )
    return rows


def targets_markdown(rows: list[dict]) -> str:
    """The target rows as a Markdown table."""
    lines = ["| measure | target | measured | met |", "| --- | --- | ---: | --- |"]
    for r in rows:
        measured = "–" if r["value"] is None else f"{r['value']:.4g} {r['unit']}"
        met = "not run" if r["value"] is None else _VERDICT[r["met"]]
        lines.append(f"| {r['measure']} | {_target_cell(r['target'], r['unit'])} | {measured} | {met} |")
    return "\n".join(lines) + "\n"


def runs_markdown(runs: list[list[dict]]) -> str:
    """Several runs' target rows (each in :data:`TARGETS`' order) as one table: the median over
    the runs, the range and each run's figure; ``met`` is judged on the median."""
    lines = [
        f"| measure | target | median of {len(runs)} runs | range | runs | met |",
        "| --- | --- | ---: | ---: | --- | --- |",
    ]
    for k, t in enumerate(TARGETS):
        values = [r[k]["value"] for r in runs if r[k]["value"] is not None]
        if not values:
            lines.append(f"| {t.measure} | {t.cell} | – | – | – | not run |")
            continue
        med = statistics.median(values)
        each = ", ".join(f"{v:.4g}" for v in values)
        lines.append(f"| {t.measure} | {t.cell} | {med:.4g} {t.unit} | {_span(values)} | {each} | {t.verdict(med)} |")
    return "\n".join(lines) + "\n"


def _span(values: list[float]) -> str:
    """``min-max`` of the runs' values, as every table prints them."""
    return f"{min(values):.4g}-{max(values):.4g}"


def _median_cell(values: list[float], unit: str) -> str:
    if not values:
        return "–"
    return f"{statistics.median(values):.4g} {unit} ({_span(values)})"


def run_label(data: dict) -> str:
    """What a run's speed rows ran with: its ``--controller`` (files without one: reference) and,
    when not the reference, the tracker's GRF estimate (``contacts.grf.backend``)."""
    label = f"`--controller {data.get('controller', 'reference')}`"
    grf = str(data.get("grf_backend", "reference"))
    return label if grf == "reference" else f"{label} + `contacts.grf.backend: {grf}`"


def controllers_markdown(groups: dict[str, list[list[dict]]]) -> str:
    """Runs grouped by what they ran with (:func:`run_label`: ``--controller`` and the GRF estimate): per target that follows
    the run's controller, each group's median over its runs with the range, and whether that
    median meets the target; the other rows give the median over all runs in every column."""
    names = list(groups)
    every = [r for n in names for r in groups[n]]
    head = " | ".join(f"{n} ({len(groups[n])} runs): median (range)" for n in names)
    lines = [
        f"| measure | target | {head} | met ({', '.join(n.replace('`--controller ', '').replace('`', '') for n in names)}) |",
        "| --- | --- |" + " ---: |" * len(names) + " --- |",
    ]
    for k, t in enumerate(TARGETS):
        cells, met = [], []
        for n in names:
            pool = groups[n] if t.follows_controller else every
            values = [r[k]["value"] for r in pool if r[k]["value"] is not None]
            note = "" if t.follows_controller else f", all {len(every)} runs"
            cells.append(_median_cell(values, t.unit) + note)
            met.append("–" if not values else t.verdict(statistics.median(values)))
        lines.append(f"| {t.measure} | {t.cell} | {' | '.join(cells)} | {' / '.join(met)} |")
    return "\n".join(lines) + "\n"


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(description="Print issue 22's target table of `go2trav bench` JSON files.")
    parser.add_argument("bench_json", nargs="+", help="files written by `go2trav bench speed` (or any bench run)")
    parser.add_argument(
        "--by-controller",
        action="store_true",
        help="group the runs by the controller they ran with (their `controller`; files without one: "
        "reference) and give each group's medians side by side",
    )
    args = parser.parse_args(argv)
    runs, controllers, loads = [], [], []
    for path in args.bench_json:
        try:
            data = json.loads(Path(path).read_text())
            runs.append(speed_targets(data["components"]))
            load = (data.get("machine") or {}).get("load")
            if load is not None:  # runs since the fourteenth round record it
                loads.append(f"- `{path}`: {load_summary(load)}\n")
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            print(f"bench_json: cannot read {path!r}: {exc}", file=sys.stderr)
            return 2
        controllers.append(run_label(data))
    if args.by_controller:
        groups: dict[str, list[list[dict]]] = {}
        for rows, name in zip(runs, controllers):
            groups.setdefault(name, []).append(rows)
        sys.stdout.write(controllers_markdown(groups))
    else:
        sys.stdout.write(targets_markdown(runs[0]) if len(runs) == 1 else runs_markdown(runs))
    if loads:
        sys.stdout.write("\nThe machine while each run ran (`machine.load`):\n\n" + "".join(loads))
    return 0


if __name__ == "__main__":
    sys.exit(run_entry_point(main))
