"""Issue 22, fourth round: what a replan's new costmap shares with the previous one gives the same plans.

The compiled search reads the footprint stack (bool) and the padded cell costs instead of
the (bins x cells) float stack, and a costmap whose lethal cells equal the previous
costmap's reuses its footprint stack; both are checked against the arrays they replace.
"""

from __future__ import annotations

import numpy as np

from planning import costmap as costmap_module
from planning.costmap import Costmap
from planning.lattice import LatticeConfig, LatticePlanner
from planning.primitives import generate_primitives
from tests.planning.test_footprint_stack import reference_stack
from tests.planning.test_lattice_core import free_pose, random_map


def test_stack_and_cell_costs_read_as_the_flat_cost_stack():
    prims = generate_primitives(0.1, 0.5, "diff", 16)
    for seed in (0, 1, 2):
        graph = LatticePlanner(random_map(seed), prims).graph
        stack, cpad, cf = graph._stack.reshape(-1), graph._cpad.reshape(-1), graph._cf
        assert np.array_equal(cf, np.where(graph._stack, np.inf, graph._cpad[None]).reshape(-1))
        nxp, nyp = graph._cpad.shape
        rng = np.random.default_rng(seed)
        for table in graph._tables:
            for _ in range(20):  # any cell of the map (its padding holds every move's samples)
                base = (int(rng.integers(graph.pad, nxp - graph.pad)) * nyp) + int(
                    rng.integers(graph.pad, nyp - graph.pad)
                )
                i, c = table["offs"] + base, table["coffs"] + base
                assert np.array_equal(np.where(stack[i], np.inf, cpad[c]), cf[i])


def test_costmaps_with_the_same_lethal_cells_share_the_footprint_stack():
    a, b = random_map(20), random_map(21)
    same_lethal = Costmap(np.clip(a.cost * 0.5, 0, 1), a.lethal, a.origin_xy, a.resolution_m, a.config)
    sa = a.footprint_lethal_stack(7)
    assert same_lethal.footprint_lethal_stack(7) is sa  # only the costs differ: shared
    sb = b.footprint_lethal_stack(7)  # other lethal cells: built, and equal to a fresh build
    assert sb is not sa and np.array_equal(sb, reference_stack(b, 7)) and not sb.flags.writeable
    assert np.array_equal(sa, reference_stack(a, 7))
    # a new costmap with a's lethal cells after b's: the latest stack is b's, so a's is rebuilt, equal
    again = Costmap(a.cost, a.lethal, a.origin_xy, a.resolution_m, a.config)
    assert np.array_equal(again.footprint_lethal_stack(7), sa)


def test_plans_with_a_shared_stack_equal_plans_with_a_fresh_one():
    prims = generate_primitives(0.1, 0.5, "diff", 16)
    rng = np.random.default_rng(3)
    base = random_map(30)
    costlier = Costmap(np.clip(base.cost * 1.7, 0, 1), base.lethal, base.origin_xy, base.resolution_m, base.config)
    requests = [(free_pose(base, rng), free_pose(base, rng)) for _ in range(3)]
    for compiled in (True, False):
        cfg = LatticeConfig(compiled_search=compiled)
        LatticePlanner(base, prims, cfg)  # leaves its stack for the next costmap of these lethal cells
        shared = LatticePlanner(costlier, prims, cfg)
        assert shared.graph._stack is base.footprint_lethal_stack(shared.graph.pad)
        costmap_module._COVERAGE.clear()
        fresh_map = Costmap(costlier.cost, costlier.lethal, costlier.origin_xy, costlier.resolution_m, costlier.config)
        fresh = LatticePlanner(fresh_map, prims, cfg)
        assert fresh.graph._stack is not shared.graph._stack
        for s, g in requests:
            p, q = shared.plan(s, g), fresh.plan(s, g)
            assert (p.status, p.reason, p.expansions, p.cost) == (q.status, q.reason, q.expansions, q.cost)
            np.testing.assert_array_equal(p.poses, q.poses)


def test_warm_up_compiles_the_signature_a_plan_uses():
    """The first plan of a process must not load a second specialisation of the search (the
    footprint stack is read-only: warm_up compiles for that)."""
    from planning import compiled_search, lattice_core

    compiled_search.warm_up()
    before = set(lattice_core.search.signatures)
    cm, rng = random_map(3), np.random.default_rng(3)
    planner = LatticePlanner(cm, generate_primitives(0.1, 0.5, "diff", 16))
    assert not planner.graph._stack.flags.writeable  # what costmaps hand the search
    planner.plan(free_pose(cm, rng), free_pose(cm, rng))
    assert set(lattice_core.search.signatures) == before
