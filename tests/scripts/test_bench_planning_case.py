"""The maze-like case of ``bench planning`` plans the same on the compiled and the Python search.

(In ``tests/scripts``: it uses the bench's case, and library tests do not import ``scripts``.)
"""

from __future__ import annotations

from planning.lattice import LatticeConfig, LatticePlanner
from planning.primitives import generate_primitives
from scripts.bench_planning import maze_costmap


def test_maze_case_of_bench_planning_is_equal_on_both_paths():
    cm, start, goal = maze_costmap()
    prims = generate_primitives(0.1, 0.5, "diff", 16)
    a = LatticePlanner(cm, prims, LatticeConfig(compiled_search=False)).plan(start, goal)
    b = LatticePlanner(cm, prims).plan(start, goal)
    assert a.found and (a.cost, a.expansions) == (b.cost, b.expansions)
    assert a.length_m > 19.0  # the walls force a detour longer than the 18 m straight line
