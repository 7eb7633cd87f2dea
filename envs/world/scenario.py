"""Scenario files: the YAML contract of DESIGN.md parsed into frozen dataclasses.

A scenario is data, not code: a rectangular world ``[0, size_x] x [0, size_y]``, a set of
visually distinct surfaces (friction, favourable or not, procedural texture), patches that
paint surfaces onto the ground (later patches cover earlier ones), optional smooth elevation
(ramps, bumps), optional box walls, and a start and goal pose ``[x, y, yaw]``.

Every problem with a file is reported as one :class:`ScenarioError` whose message names the
offending key (a path such as ``patches[2].surface``) and its value. Keys that this version
does not know are accepted with a warning, so files written for later versions still load.

Example::

    scn = load_scenario("paper_sim")           # a built-in name
    scn = load_scenario("my_worlds/field.yaml")  # or a path

The dataclasses live in :mod:`envs.world.scenario_types`, the parser in
:mod:`envs.world.scenario_parse` and the footprint checks in :mod:`envs.world.footprint`;
this module loads files and built-ins and re-exports those names.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml

from envs.world.footprint import FOOTPRINT_M, footprint_corners, footprint_problem  # noqa: F401  (re-exported)
from envs.world.scenario_parse import MAX_FRICTION, MAX_WORLD_EXTENT_M, parse_scenario  # noqa: F401  (re-exported)
from envs.world.scenario_types import (  # noqa: F401  (re-exported: the scenario's public names)
    ELEVATION_KINDS,
    TEXTURE_KINDS,
    Elevation,
    Patch,
    Scenario,
    ScenarioError,
    Surface,
    TextureSpec,
    Wall,
)

BUILTIN_DIR = "scenarios"


def builtin_scenarios() -> tuple[str, ...]:
    """Names of the scenarios shipped with the package."""
    folder = resources.files("envs") / BUILTIN_DIR
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name, or a YAML file by path."""
    text, source = scenario_text(name_or_path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"scenario '{name_or_path}' is not valid YAML: {str(exc).splitlines()[0]}") from None
    return parse_scenario(data, source=source)


def scenario_text(name_or_path: str | Path) -> tuple[str, str]:
    """The YAML text of a built-in scenario (by name) or of a file (by path), and its source label
    (``builtin:NAME`` or the path); a :class:`ScenarioError` when there is none."""
    s = str(name_or_path)
    path = Path(s)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise ScenarioError(f"scenario file '{s}' does not exist")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ScenarioError(
                f"scenario file '{s}' is not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start})"
            ) from None
        source = str(path)
    else:
        if s not in builtin_scenarios():
            raise ScenarioError(
                f"scenario '{s}' is neither a file nor a built-in name (built-in: {', '.join(builtin_scenarios())})"
            )
        text = (resources.files("envs") / BUILTIN_DIR / f"{s}.yaml").read_text()
        source = f"builtin:{s}"
    return text, source
