"""Benchmark: evidential-regressor inference throughput on one CPU core (issue 6: >= 200k patches/s).

Measures :meth:`TraversabilityModel.predict` (scaler folded into the first layer, forward
pass, NIG to physical units and variances, numpy out) and ``predict_scores`` beside a
reference, the bare network forward pass on an already-standardised tensor in the same
8192-row batches, all with one torch thread; best of ``--repeats``.
"""

from __future__ import annotations

import time


def bench(args) -> dict:
    import numpy as np
    import torch

    from traversability.learning.regressor import TraversabilityModel

    n = 50_000 if getattr(args, "quick", False) else 200_000
    repeats = max(1, int(getattr(args, "repeats", 5)))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        rng = np.random.default_rng(0)
        X = rng.normal(size=(n, 384)).astype(np.float32)
        model = TraversabilityModel.from_training_data(X[:2000], rng.normal(size=(2000, 5)), np.ones((2000, 5)), seed=0)
        model.set_score_reference(X[:2000])
        xs = model.standardise(X)

        def timed(fn) -> float:
            fn()  # warm-up
            best = float("inf")
            for _ in range(repeats):
                t0 = time.perf_counter()
                fn()
                best = min(best, time.perf_counter() - t0)
            return best

        def net_only() -> None:
            with torch.no_grad():
                for i in range(0, n, 8192):
                    model.net(xs[i : i + 8192])

        t_net = timed(net_only)
        t_predict = timed(lambda: model.predict(X))
        t_scores = timed(lambda: model.predict_scores(X))
    finally:
        torch.set_num_threads(threads)
    return {
        "patches": n,
        "threads": 1,
        "repeats": repeats,
        "timing": "best of repeats",
        "predict_patches_per_s": round(n / t_predict),
        "predict_scores_patches_per_s": round(n / t_scores),
        "reference_net_forward_patches_per_s": round(n / t_net),
        "target_patches_per_s": 200_000,
        "meets_target": n / t_predict >= 200_000,
    }
