"""The closed-loop methods (paper, Sec. IV-D), in one place: the trial runner
(:mod:`scripts.closed_loop`), the experiment tree's checks (:mod:`scripts.config`) and the flag checks
(:mod:`scripts.argcheck_scope`) read them here, a module light enough for any of them to import."""

#: every method a trial can run: the offline model, the continual learner (CL-P), replay without
#: the anchor gate, tau = 1 everywhere (naive) and the ground truth (oracle)
METHODS: tuple[str, ...] = ("offline", "clp", "replay", "naive", "oracle")
#: the methods whose map a model learns: they need a ``--model``
LEARNED: tuple[str, ...] = ("offline", "clp", "replay")
#: the methods that keep learning: their learner also reads the train run beside the model
#: (``report.json`` and ``split.npz``: the anchor, replay and model-selection splits)
CONTINUAL: tuple[str, ...] = ("clp", "replay")
#: what :data:`CONTINUAL` methods read from the model's folder
TRAIN_RUN_FILES: tuple[str, ...] = ("report.json", "split.npz")


def methods_problem(methods) -> str | None:
    """What is wrong with a list of methods to run (unknown, repeated or none), or None."""
    bad = [m for m in methods if m not in METHODS]
    if bad:
        return f"unknown {bad}; choose from {list(METHODS)}"
    if not methods or len(set(methods)) != len(methods):
        return f"give distinct methods of {list(METHODS)}"
    return None
