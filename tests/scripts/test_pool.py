"""scripts.pool.run_tasks: every task and follow-up runs once, in each backend; chains go depth first."""

from __future__ import annotations

import pytest

from scripts.pool import run_tasks


def square_chain(task: tuple[str, int]) -> tuple[str, int, int]:
    name, k = task
    return name, k, k * k


def _run(workers: int, backend: str) -> list[tuple[str, int, int]]:
    seen = []

    def on_result(r):
        seen.append(r)
        name, k, _ = r
        return [(name, k + 1)] if k < 3 else []  # each chain: trials 1, 2, 3 in sequence

    run_tasks(square_chain, [("a", 1), ("b", 1), ("c", 1)], workers, backend, on_result)
    return seen


def test_inline_runs_chains_depth_first():
    assert [(n, k) for n, k, _ in _run(1, "process")] == [(n, k) for n in "abc" for k in (1, 2, 3)]


def test_a_process_pool_runs_every_task_once_and_each_chain_in_order():
    seen = _run(2, "process")
    assert sorted(seen) == sorted((n, k, k * k) for n in "abc" for k in (1, 2, 3))
    for n in "abc":
        assert [k for m, k, _ in seen if m == n] == [1, 2, 3]


@pytest.mark.slow
def test_ray_runs_every_task_once_and_each_chain_in_order():
    pytest.importorskip("ray")
    seen = _run(2, "ray")
    assert sorted(seen) == sorted((n, k, k * k) for n in "abc" for k in (1, 2, 3))
    for n in "abc":
        assert [k for m, k, _ in seen if m == n] == [1, 2, 3]
