"""Save and restore the whole state of a :class:`~traversability.continual.learner.ContinualLearner`.

A campaign of trials (``go2trav campaign``) carries one learner from trial to trial and
must survive a kill between them: after each trial the learner is written to a folder and
the next trial (or a ``--resume`` after a crash) restores it, so an interrupted chain
continues exactly as an uninterrupted one would.

What is saved (everything that decides a later update, Sec. III-D):

* the deployed model (``deployed.pt``, the regressor checkpoint format);
* the online memory (rows, the slip reservoir behind its quantile bins and its RNG state),
  the recent-train and recent-validation buffers and the near-duplicate descriptor index;
* the gate's counters (``counts``: updates so far, which also seeds the next candidate),
  the event log, the largest replay draw, the learner's configuration (the calibrated lr
  included) and torch's global RNG state (``learner.npz``).

The anchor and the offline replay set are not saved: they are the train run's split, which
the caller reloads (they never change during a campaign). Both files are written atomically
(:mod:`common.atomic`); a caller that needs the pair to appear together writes them into a
temporary folder and renames it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from common.atomic import write_atomic
from common.config import config_to_dict
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner, _Buffer
from traversability.learning.regressor import TraversabilityModel

MODEL_FILE = "deployed.pt"
STATE_FILE = "learner.npz"
FORMAT = 1


def _buffer_arrays(buf: _Buffer, prefix: str) -> dict[str, np.ndarray]:
    X, Y, C = buf.arrays()
    return {f"{prefix}_X": X, f"{prefix}_Y": Y, f"{prefix}_C": C}


def _fill_buffer(buf: _Buffer, z, prefix: str) -> None:
    for x, y, c in zip(z[f"{prefix}_X"], z[f"{prefix}_Y"], z[f"{prefix}_C"]):
        buf.append(x, y, c)


def save_learner_state(learner: ContinualLearner, folder: str | os.PathLike) -> Path:
    """Write ``folder/deployed.pt`` and ``folder/learner.npz``; returns ``folder``.

    A learner in thread mode is waited for first, so no candidate is in flight."""
    import torch

    learner.wait()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with learner._lock:
        mem = learner.memory
        meta = {
            "format": FORMAT,
            "config": config_to_dict(learner.config),
            "counts": dict(learner.counts),
            "events": list(learner.events),
            "max_replay_drawn": int(learner.max_replay_drawn),
            "memory_rng": mem._rng.bit_generator.state,
            "memory_seen": int(mem._seen),
        }
        arrays = {
            "meta": np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8),
            "memory_X": mem.X,
            "memory_Y": mem.Y,
            "memory_C": mem.C,
            "memory_slips": mem._slips,
            "index_u": learner._index._u[: len(learner._index)],
            "torch_rng": torch.get_rng_state().numpy(),
            **_buffer_arrays(learner._train, "train"),
            **_buffer_arrays(learner._val, "val"),
        }
        deployed = learner.deployed
    deployed.save(folder / MODEL_FILE)
    write_atomic(folder / STATE_FILE, lambda fh: np.savez(fh, **arrays))
    return folder


def load_learner_state(
    folder: str | os.PathLike, anchor, offline=None, trainer=None, restore_torch_rng: bool = True, selection=None
) -> ContinualLearner:
    """A learner equal to the one :func:`save_learner_state` wrote into ``folder``.

    ``anchor``, ``offline`` and ``selection`` are the same sets the saved learner was built with."""
    import torch

    folder = Path(folder)
    with np.load(folder / STATE_FILE, allow_pickle=False) as z:
        meta = json.loads(bytes(z["meta"]).decode("utf-8"))
        if meta.get("format") != FORMAT:
            raise ValueError(f"{folder / STATE_FILE}: learner state format {meta.get('format')!r}, expected {FORMAT}")
        arrays = {k: z[k] for k in z.files}
    config = ContinualConfig.from_dict(meta["config"])
    model = TraversabilityModel.load(folder / MODEL_FILE)
    learner = ContinualLearner(model, anchor, config, offline=offline, trainer=trainer, selection=selection)
    mem = learner.memory
    mem.X, mem.Y, mem.C = arrays["memory_X"], arrays["memory_Y"], arrays["memory_C"]
    mem._slips, mem._seen = arrays["memory_slips"], int(meta["memory_seen"])
    mem._rng.bit_generator.state = meta["memory_rng"]
    _fill_buffer(learner._train, arrays, "train")
    _fill_buffer(learner._val, arrays, "val")
    index_u = arrays["index_u"]  # stored unit vectors, kept bit for bit (reset() would renormalise)
    if len(index_u):
        learner._index._u, learner._index._n = index_u.astype(np.float64).copy(), len(index_u)
    learner.counts = {k: int(v) for k, v in meta["counts"].items()}
    learner.events = list(meta["events"])
    learner.max_replay_drawn = int(meta["max_replay_drawn"])
    if restore_torch_rng:
        torch.set_rng_state(torch.from_numpy(arrays["torch_rng"].copy()))
    return learner
