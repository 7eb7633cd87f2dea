"""Run picklable tasks in parallel: in this process, a process pool, or Ray tasks.

One pattern for ``go2trav trials`` (independent trials) and ``go2trav campaign`` (chains of
trials, each trial submitted when the one before it in its chain has finished):
:func:`run_tasks` calls ``fn(task)`` for every task, hands each result to ``on_result`` as
it arrives, and submits whatever follow-up tasks ``on_result`` returns. ``workers <= 1``
runs everything here, in order; ``backend="ray"`` (extra ``dist``) runs ``fn`` as Ray
tasks on a local instance; otherwise a ``spawn`` process pool runs it. At most ``workers``
tasks are in flight and follow-ups go first, so chains finish one after another (depth
first) rather than all advancing together: an interrupted run leaves whole chains behind.
"""

from __future__ import annotations

import argparse
from collections import deque
from typing import Any, Callable, Iterable

BACKENDS: tuple[str, ...] = ("process", "ray")


def add_parallel_arguments(parser: argparse.ArgumentParser, unit: str) -> None:
    """``--workers`` and ``--backend``, the flags of :func:`run_tasks`, for a command whose tasks are ``unit``."""
    parser.add_argument("--workers", type=int, default=1, help=f"{unit} run in parallel")
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="process",
        help=f"how {unit} run in parallel: a process pool, or Ray tasks (extra dist)",
    )


def run_tasks(
    fn: Callable[[Any], Any],
    tasks: Iterable[Any],
    workers: int,
    backend: str,
    on_result: Callable[[Any], Iterable[Any] | None],
) -> None:
    """Run ``fn`` on every task and on every follow-up task ``on_result(result)`` returns."""
    if backend == "ray":
        _run_ray(fn, list(tasks), workers, on_result)
    elif workers <= 1:
        queue = deque(tasks)
        while queue:
            queue.extendleft(reversed(list(on_result(fn(queue.popleft())) or ())))
    else:
        _run_processes(fn, list(tasks), workers, on_result)


def _run_ray(fn, tasks: list, workers: int, on_result) -> None:
    try:
        import ray
    except ImportError:
        from scripts.errors import UserError

        raise UserError("--backend ray needs the `dist` extra: pip install 'go2-traversability[dist]'") from None
    if not ray.is_initialized():
        ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(fn)
    backlog, pending = deque(tasks), []
    while backlog or pending:
        while backlog and len(pending) < max(1, workers):
            pending.append(remote.remote(backlog.popleft()))
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            backlog.extendleft(reversed(list(on_result(ray.get(ref)) or ())))


def _run_processes(fn, tasks: list, workers: int, on_result) -> None:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    backlog, pending = deque(tasks), set()
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        while backlog or pending:
            while backlog and len(pending) < workers:
                pending.add(pool.submit(fn, backlog.popleft()))
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                backlog.extendleft(reversed(list(on_result(f.result()) or ())))
