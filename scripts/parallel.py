"""Run one picklable function over many specs: in this process, a process pool, or Ray tasks.

The one parallel runner of the commands that fan out work: ``trials`` (a trial per spec)
and ``benchmark`` (a world per spec). ``workers <= 1`` runs the specs here, in order;
otherwise a ``spawn`` process pool of ``workers`` processes, or with ``backend="ray"``
(extra ``dist``) Ray tasks of one CPU each on a local Ray of ``workers`` CPUs. Results reach
``on_result`` as each finishes (completion order), so a caller can write them as they come.
"""

from __future__ import annotations

from typing import Any, Callable, Iterable


def run_all(fn: Callable[[Any], Any], specs: Iterable[Any], workers: int, backend: str, on_result) -> None:
    """Call ``on_result(fn(spec))`` for every spec; ``fn`` must be a module-level function."""
    specs = list(specs)
    if backend == "ray":
        try:
            import ray
        except ImportError:
            from scripts.errors import UserError

            raise UserError("--backend ray needs the `dist` extra: pip install 'go2-traversability[dist]'") from None
        if not ray.is_initialized():
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
        remote = ray.remote(num_cpus=1)(fn)
        pending = {remote.remote(s): s for s in specs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                pending.pop(ref)
                on_result(ray.get(ref))
        return
    if workers <= 1:
        for s in specs:
            on_result(fn(s))
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(fn, s) for s in specs]
        for f in as_completed(futures):
            on_result(f.result())
