"""Scenario contract: built-ins parse, any valid file parses, malformed files name key and value."""

from __future__ import annotations

import copy

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from envs.world.scenario import (
    ScenarioError,
    builtin_scenarios,
    load_scenario,
    parse_scenario,
)

VALID = {
    "name": "t",
    "size": [10.0, 8.0],
    "default_surface": "floor",
    "surfaces": {
        "floor": {"friction": 1.1, "favorable": True, "texture": {"kind": "tiles", "seed": 1}},
        "ice": {"friction": 0.45, "favorable": False, "texture": {"kind": "noise", "seed": 2}},
    },
    "patches": [
        {"surface": "ice", "rect": [3.0, 2.0, 6.0, 6.0]},
        {"surface": "floor", "polygon": [[4, 3], [5, 3], [4.5, 4]]},
    ],
    "elevation": [
        {"kind": "ramp", "rect": [7.0, 0.0, 9.0, 8.0], "rise": 0.1, "axis": "x"},
        {"kind": "bump", "center": [2.0, 6.0], "radius": 1.0, "height": 0.08},
    ],
    "start": [1.0, 4.0, 0.0],
    "goal": [9.0, 4.0, 0.0],
}


def test_builtins_parse():
    names = builtin_scenarios()
    assert {"paper_sim", "quick", "stream"} <= set(names)
    paper = load_scenario("paper_sim")
    assert paper.goal_distance_m() == pytest.approx(15.0)
    fr = {n: s.friction for n, s in paper.surfaces.items()}
    assert sorted(fr.values()) == [0.45, 0.45, 1.1]
    assert sum(s.favorable for s in paper.surfaces.values()) == 1
    assert len({s.texture.kind for s in paper.surfaces.values()}) == 3  # visually distinct
    quick = load_scenario("quick")
    assert len(quick.surfaces) == 2 and max(quick.size) <= 10
    stream = load_scenario("stream")
    assert "floor" in stream.surfaces and len(stream.surfaces) == 4


def test_file_path_loads(tmp_path):
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(VALID))
    scn = load_scenario(f)
    assert scn.name == "t" and len(scn.patches) == 2 and scn.patches[1].polygon is not None


def test_unknown_name_is_refused():
    with pytest.raises(ScenarioError, match="neither a file nor a built-in"):
        load_scenario("no_such_world")


def _mutated(path: list, value):
    d = copy.deepcopy(VALID)
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


@pytest.mark.parametrize(
    "path,value,key,shown",
    [
        (["patches", 0, "surface"], "mud", "patches[0].surface", "'mud'"),
        (["surfaces", "ice", "friction"], 0.0, "surfaces.ice.friction", "0.0"),
        (["surfaces", "ice", "friction"], -1, "surfaces.ice.friction", "-1"),
        (["patches", 0, "rect"], [3.0, 2.0, 16.0, 6.0], "patches[0].rect", "16.0"),
        (["start"], [-1.0, 4.0, 0.0], "start", "-1.0"),
        (["goal"], [9.0, 40.0, 0.0], "goal", "40.0"),
        (["size"], KeyError, "size", "None"),
        (["surfaces", "floor", "favorable"], "yes", "surfaces.floor.favorable", "'yes'"),
        (["size"], "big", "size", "'big'"),
        (["default_surface"], "lava", "default_surface", "'lava'"),
        (["elevation", 0, "kind"], "cliff", "elevation[0].kind", "'cliff'"),
        (["surfaces", "floor", "texture", "kind"], "plaid", "surfaces.floor.texture.kind", "'plaid'"),
    ],
)
def test_malformed_names_key_and_value(path, value, key, shown):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_mutated(path, value))
    msg = str(info.value)
    assert "\n" not in msg
    assert f"'{key}'" in msg and shown in msg


def test_unknown_keys_warn_but_load():
    d = copy.deepcopy(VALID)
    d["lighting"] = "noon"
    with pytest.warns(UserWarning, match="lighting"):
        parse_scenario(d)


def test_start_inside_wall_refused():
    d = copy.deepcopy(VALID)
    d["walls"] = [{"rect": [0.5, 3.5, 1.5, 4.5], "height": 0.4}]
    with pytest.raises(ScenarioError, match=r"'start'.*walls\[0\]"):
        parse_scenario(d)


# ----------------------------------------------------------------- fuzzing the validator
_junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 50),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(-5, 50), max_size=5),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
_paths = st.sampled_from(
    [
        ["name"],
        ["size"],
        ["size", 0],
        ["default_surface"],
        ["surfaces"],
        ["surfaces", "ice"],
        ["surfaces", "ice", "friction"],
        ["surfaces", "ice", "favorable"],
        ["surfaces", "ice", "texture"],
        ["surfaces", "ice", "texture", "seed"],
        ["patches"],
        ["patches", 0],
        ["patches", 0, "rect"],
        ["patches", 1, "polygon"],
        ["patches", 0, "surface"],
        ["elevation", 0, "rise"],
        ["elevation", 1, "center"],
        ["elevation", 1, "radius"],
        ["start"],
        ["goal"],
        ["start", 1],
        ["goal", 2],
    ]
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=_paths, value=st.one_of(_junk, st.just(KeyError)))
def test_fuzzed_files_parse_or_fail_with_one_named_line(path, value):
    try:
        d = _mutated(path, value)
    except (KeyError, IndexError, TypeError):
        return
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            scn = parse_scenario(d)
        except ScenarioError as exc:
            msg = str(exc)
            assert "\n" not in msg and msg.startswith("scenario key '")
            return
    # Accepted: it must honour the contract.
    assert scn.size[0] > 0 and scn.size[1] > 0
    assert all(s.friction > 0 for s in scn.surfaces.values())
    for pose in (scn.start, scn.goal):
        assert 0 <= pose[0] <= scn.size[0] and 0 <= pose[1] <= scn.size[1]
    assert all(pt.surface in scn.surfaces for pt in scn.patches)


def test_the_example_in_docs_scenarios_md_parses():
    """docs/scenarios.md is the contract users read: its example must be a valid scenario."""
    import re
    from pathlib import Path

    import yaml

    from envs.world.scenario import parse_scenario

    text = (Path(__file__).resolve().parents[2] / "docs" / "scenarios.md").read_text()
    example = re.search(r"```yaml\n(.*?)```", text, re.S).group(1)
    scn = parse_scenario(yaml.safe_load(example))
    assert scn.name == "paper_sim" and len(scn.walls) == 1 and len(scn.elevation) == 2
