"""Guarded continual adaptation, CL-P (paper, Sec. III-D), and its two ablations.

Mechanism (DESIGN.md, "continual", "candidate", "gate"):

1. Each accepted sample goes to recent validation or recent training by a stable hash
   of (session id, touchdown stamp) (:func:`traversability.continual.replay.is_validation`, 20 %
   validation); a descriptor with cosine similarity > 0.995 to one already held (recent
   buffers, the block being trained, the online memory) is rejected as a near-duplicate.
2. With >= 50 recent-train and >= 10 recent-validation samples an update opportunity
   starts: the recent-train block is joined by a replay draw of <= 150 samples
   (Eq. paper_replay_set) from the online memory (<= 1000, slip-stratified), plus
   offline samples when given; a candidate copied from the deployed parameters is
   trained for <= 50 optimiser steps.
3. The candidate is judged by Eq. (paper_promotion_gate) (:mod:`traversability.continual.gate`)
   on J_rec (recent validation block) and J_anc (the anchor, never used for gradients).
   An accepted candidate is written to a staging checkpoint, reloaded, run on a probe
   batch (finite outputs required), renamed over the live checkpoint and swapped in
   under a lock; otherwise the deployed model keeps serving.
4. Afterwards the recent-train block is consolidated into the online memory and both
   recent buffers start over. The recent-validation block is *discarded*: it served one
   decision as recent held-out data and never enters gradients or the memory, so every
   J_rec is measured on contacts no model has trained on.

Deviations, off by default (README "Refit candidates"): ``refit_every`` (every n-th candidate a
refit, :mod:`traversability.continual.refit`), ``replay_scope: consolidate`` (replay every row).

Variants: ``clp`` (both gate tests), ``replay`` (recent test only, no anchor constraint),
``naive`` (no replay and no gate; non-finite candidates are still refused).
Modes: ``thread`` trains candidates in a background thread (:meth:`predict` never waits
for training), ``inline`` runs the same steps synchronously, reproducibly.
Every candidate leaves one JSON line in the event log.
"""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path
from typing import Any, Callable

import numpy as np

from common.atomic import fsync_dir, remove_stale_temporaries
from traversability.continual import gate as _gate
from traversability.continual.config import ContinualConfig
from traversability.continual.refit import refit_candidate
from traversability.continual.replay import DescriptorIndex, SlipMemory, is_validation, replay_set
from traversability.learning.metrics import nll_contributions
from traversability.learning.regressor import Prediction, TraversabilityModel
from traversability.learning.training import train_steps

#: trainer(candidate, X, Y, C, steps, seed) -> None: updates the candidate in place
Trainer = Callable[[TraversabilityModel, np.ndarray, np.ndarray, np.ndarray, int, int], None]


def _xyc(data) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if hasattr(data, "X") and hasattr(data, "Y") and hasattr(data, "C"):
        return np.asarray(data.X, np.float32), np.asarray(data.Y, np.float64), np.asarray(data.C, np.float64)
    X, Y, C = data
    return np.asarray(X, np.float32), np.asarray(Y, np.float64), np.asarray(C, np.float64)


class _Buffer:
    """Growable (X, Y, C) block."""

    def __init__(self, dim: int) -> None:
        self.X: list[np.ndarray] = []
        self.Y: list[np.ndarray] = []
        self.C: list[np.ndarray] = []
        self.dim = dim

    def __len__(self) -> int:
        return len(self.X)

    def append(self, x: np.ndarray, y: np.ndarray, c: np.ndarray) -> None:
        self.X.append(x)
        self.Y.append(y)
        self.C.append(c)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.X:
            return np.zeros((0, self.dim), np.float32), np.zeros((0, 5)), np.zeros((0, 5))
        return np.stack(self.X).astype(np.float32), np.stack(self.Y), np.stack(self.C)


def remove_stale_candidates(checkpoint_path: Path) -> list[Path]:
    """Delete ``live.pt.candidate`` and the temporaries of ``live.pt`` and of the candidate that a
    kill between :meth:`ContinualLearner._install`'s two renames leaves behind."""
    return remove_stale_temporaries(checkpoint_path, ("", ".candidate"))


class ContinualLearner:
    """Online learner that serves a deployed model and promotes gated candidates.

    ``model``: the deployed starting checkpoint (it is copied; the caller's object is not
    modified). ``anchor``: (X, Y, C) or a SampleSet held out from every gradient step.
    ``checkpoint_path``: the live checkpoint; written now (atomically) with the deployed
    model, afterwards replaced only by validated candidates. ``event_log``: JSONL path (appended) or None. ``offline``:
    optional (X, Y, C) replayed beside the online memory. ``trainer`` replaces the default
    candidate optimiser (:func:`traversability.learning.training.train_steps`), e.g. in tests.
    """

    def __init__(
        self,
        model: TraversabilityModel,
        anchor,
        config: ContinualConfig | None = None,
        checkpoint_path: str | os.PathLike | None = None,
        event_log: str | os.PathLike | None = None,
        offline=None,
        trainer: Trainer | None = None,
        selection=None,
    ) -> None:
        self.config = config or ContinualConfig()
        self._anchor = _xyc(anchor)
        if len(self._anchor[0]) == 0:
            raise ValueError("ContinualLearner needs a non-empty anchor set")
        self._offline = _xyc(offline) if offline is not None else None
        self._selection = _xyc(selection) if selection is not None else None
        if self.config.refit_every and (self._offline is None or self._selection is None):
            raise ValueError(
                "ContinualConfig.refit_every needs the offline fit split (offline=) and the offline "
                "model-selection split (selection=): refit candidates train on the one, stop on the other"
            )
        self._dim = model.config.input_dim
        self._deployed = model.copy()
        self._model_lock = threading.Lock()  # guards only the deployed reference
        self._lock = threading.RLock()  # guards buffers, memory, index, counters
        self._trainer = trainer or self._default_trainer
        self.checkpoint_path = Path(checkpoint_path) if checkpoint_path is not None else None
        if self.checkpoint_path is not None:  # the live checkpoint always holds the deployed model
            remove_stale_candidates(self.checkpoint_path)
            self._deployed.save(self.checkpoint_path)
        self.event_log = Path(event_log) if event_log is not None else None
        self.memory = SlipMemory(self._dim, self.config.memory_capacity, self.config.slip_bins, seed=self.config.seed)
        self._train, self._val = _Buffer(self._dim), _Buffer(self._dim)
        self._index = DescriptorIndex(self._dim)
        self._pending: np.ndarray | None = None
        self._worker: threading.Thread | None = None
        self._error: BaseException | None = None
        self.events: list[dict[str, Any]] = []
        self.counts = {
            "observed": 0,
            "recent_train": 0,
            "recent_val": 0,
            "duplicates": 0,
            "updates": 0,
            **{r: 0 for r in _gate.REASONS},
        }
        self.max_replay_drawn = 0

    @classmethod
    def resume(
        cls, checkpoint_path: str | os.PathLike, anchor, config: ContinualConfig | None = None, **kwargs
    ) -> "ContinualLearner":
        """Restart from the live checkpoint (e.g. after a crash): it becomes the deployed model."""
        model = TraversabilityModel.load(checkpoint_path)
        return cls(model, anchor, config, checkpoint_path=checkpoint_path, **kwargs)

    # ---- serving --------------------------------------------------------------------
    @property
    def deployed(self) -> TraversabilityModel:
        """The model serving predictions now (never one being trained)."""
        with self._model_lock:
            return self._deployed

    def predict(self, X: np.ndarray) -> Prediction:
        """Predict with the deployed model; never waits for a candidate's training."""
        return self.deployed.predict(X)

    # ---- data in --------------------------------------------------------------------
    def observe(self, x: np.ndarray, y: np.ndarray, c: np.ndarray, session_id: str, stamp_s: float) -> str:
        """Take one accepted sample: 'train', 'validation' or 'duplicate'. May start an update."""
        self._raise_worker_error()
        x = np.asarray(x, np.float32).reshape(-1)
        if x.size != self._dim:
            raise ValueError(f"descriptor has {x.size} values; the model expects {self._dim}")
        y, c = np.asarray(y, np.float64).reshape(-1), np.asarray(c, np.float64).reshape(-1)
        if y.size != 5 or c.size != 5:
            raise ValueError(f"y and c need 5 values each, got {y.size} and {c.size}")
        with self._lock:
            self.counts["observed"] += 1
            if self._index.max_cosine(x) > self.config.duplicate_cosine:
                self.counts["duplicates"] += 1
                return "duplicate"
            self._index.add(x)
            if is_validation(session_id, stamp_s, self.config.val_fraction):
                self._val.append(x, y, c)
                self.counts["recent_val"] += 1
                status = "validation"
            else:
                self._train.append(x, y, c)
                self.counts["recent_train"] += 1
                status = "train"
            self._maybe_start()
        return status

    def observe_set(self, samples, on_event: Callable[[dict[str, Any]], None] | None = None) -> None:
        """Feed a SampleSet in order; ``on_event`` is called after each finished update."""
        n_events = len(self.events)
        for i in range(len(samples)):
            self.observe(
                samples.X[i], samples.Y[i], samples.C[i], str(samples.session_id[i]), float(samples.stamp_s[i])
            )
            if on_event is not None:
                while n_events < len(self.events):
                    on_event(self.events[n_events])
                    n_events += 1

    def _maybe_start(self) -> None:
        cfg = self.config
        w = self._worker
        if w is not None and w.is_alive() and w is not threading.current_thread():
            return
        if len(self._train) < cfg.min_recent_train or len(self._val) < cfg.min_recent_val:
            return
        rec_train, rec_val = self._train.arrays(), self._val.arrays()
        self._train, self._val = _Buffer(self._dim), _Buffer(self._dim)
        self._pending = rec_train[0]
        k = self.counts["updates"]
        self.counts["updates"] += 1
        if cfg.mode == "inline":
            self._update(k, rec_train, rec_val)
        else:
            self._worker = threading.Thread(
                target=self._run_worker, args=(k, rec_train, rec_val), name=f"clp-candidate-{k}", daemon=True
            )
            self._worker.start()

    def _run_worker(self, k, rec_train, rec_val) -> None:
        try:
            self._update(k, rec_train, rec_val)
        except BaseException as exc:  # surfaced on the next observe / wait
            self._error = exc

    def _raise_worker_error(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise RuntimeError("the background candidate update failed") from err

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for a candidate in flight (thread mode); True when none is left running."""
        import time

        deadline = None if timeout is None else time.monotonic() + timeout
        while (w := self._worker) is not None and w.is_alive():
            w.join(None if deadline is None else max(deadline - time.monotonic(), 0.0))
            if deadline is not None and time.monotonic() >= deadline:
                break
        self._raise_worker_error()
        return not self.training

    close = wait

    @property
    def training(self) -> bool:
        """True while a background candidate is being trained or judged."""
        return self._worker is not None and self._worker.is_alive()

    # ---- one update opportunity -----------------------------------------------------
    def _default_trainer(self, cand, X, Y, C, steps, seed) -> None:
        cfg = self.config
        train_steps(
            cand,
            X,
            Y,
            C,
            steps=steps,
            lr=cfg.lr,
            batch_size=cfg.batch_size,
            seed=seed,
            lambda_e=cfg.lambda_e,
            weight_decay=cfg.weight_decay,
            optimizer=cfg.optimizer,
            momentum=cfg.momentum,
        )

    def _replay(self, rng: np.random.Generator, everything: bool = False):
        """This update's replay set (:func:`traversability.continual.replay.replay_set`)."""
        with self._lock:
            return replay_set(self.memory, self._offline, self.config, rng, self._dim, everything)

    def train_candidate(self, k: int, rec_train) -> tuple[TraversabilityModel | None, tuple]:
        """Candidate of update ``k``: a copy of the deployed model trained <= max_steps on the
        recent-train block plus its replay draw (Eq. paper_replay_set), with a fresh optimiser.
        Returns (candidate, replay set); the candidate is None for a refit that validated no
        epoch (:func:`~traversability.continual.refit.refit_candidate`), which the gate rejects
        as non-finite. The calibration's null candidates (step candidates) use exactly this."""
        cfg = self.config
        rng = np.random.default_rng([cfg.seed, k])
        if self.is_refit(k):  # every memory and offline row; new parameters (module refit)
            rep = self._replay(rng, everything=True)
            data = tuple(np.concatenate([a, b]) for a, b in zip(rec_train, rep))
            seed = int(rng.integers(2**31))
            return refit_candidate(self.deployed, data, self._selection, seed, cfg.lambda_e), rep
        rep = self._replay(rng)
        X, Y, C = (np.concatenate([a, b]) for a, b in zip(rec_train, rep))
        cand = self.deployed.copy()
        self._trainer(cand, X, Y, C, cfg.max_steps, int(rng.integers(2**31)))
        return cand, rep

    def is_refit(self, k: int) -> bool:
        """Whether update ``k``'s candidate is a refit (``refit_every``) rather than steps."""
        cfg = self.config  # naive replays nothing, so it never refits
        return bool(cfg.refit_every) and cfg.uses_replay and (k + 1) % cfg.refit_every == 0

    def _update(self, k: int, rec_train, rec_val) -> None:
        cfg = self.config
        current = self.deployed
        cand, rep = self.train_candidate(k, rec_train)
        Xa, Ya, Ca = self._anchor
        probe = np.concatenate([rec_val[0], Xa[: cfg.probe_size]])
        finite = cand is not None and cand.outputs_finite(probe)
        j = {"J_rec_cur": current.nll(*rec_val), "J_anc_cur": current.nll(Xa, Ya, Ca)}
        if finite:
            j.update(J_rec_cand=cand.nll(*rec_val), J_anc_cand=cand.nll(Xa, Ya, Ca))
            # where a change of J_anc comes from: each indicator's share (they sum to J_anc)
            shares = {
                "J_anc_by_indicator_cur": nll_contributions(current, Xa, Ya, Ca).tolist(),
                "J_anc_by_indicator_cand": nll_contributions(cand, Xa, Ya, Ca).tolist(),
            }
        else:
            j.update(J_rec_cand=float("nan"), J_anc_cand=float("nan"))
            shares = {"J_anc_by_indicator_cur": None, "J_anc_by_indicator_cand": None}
        dec = _gate.decide(
            j["J_rec_cur"], j["J_rec_cand"], j["J_anc_cur"], j["J_anc_cand"], cfg.gate(), candidate_finite=finite
        )
        reason = dec.reason
        if dec.promote and not self._install(cand, probe):
            reason = _gate.CHECKPOINT_FAILED
        promoted = reason == _gate.PROMOTED
        with self._lock:
            self.memory.add(*rec_train)
            self._pending = None
            held = [self.memory.X] + [np.stack(b.X) for b in (self._train, self._val) if len(b)]
            self._index.reset(np.concatenate(held))
            self.counts[reason] += 1
            self.max_replay_drawn = max(self.max_replay_drawn, len(rep[0]))
        event = {
            "update": k,
            "variant": cfg.variant,
            "n_observed": self.counts["observed"],
            "n_recent_train": len(rec_train[0]),
            "n_recent_val": len(rec_val[0]),
            "n_replay": len(rep[0]),
            "n_memory": len(self.memory),
            "candidate": "refit" if self.is_refit(k) else "steps",
            "steps": cfg.max_steps,
            **{n: float(v) for n, v in j.items()},
            "anchor_limit": dec.anchor_limit,
            "decision": "promoted" if promoted else "rejected",
            "reason": reason,
            "J_anc_deployed": float(j["J_anc_cand"] if promoted else j["J_anc_cur"]),
            **shares,
        }
        self.events.append(event)
        if self.event_log is not None:
            self.event_log.parent.mkdir(parents=True, exist_ok=True)
            with open(self.event_log, "a") as fh:
                fh.write(json.dumps(event) + "\n")
        with self._lock:
            self._maybe_start()  # thread mode: samples gathered meanwhile may already suffice

    def _install(self, cand: TraversabilityModel, probe: np.ndarray) -> bool:
        """Checkpoint, reload, probe and swap in a promoted candidate; False leaves all as it was."""
        if self.checkpoint_path is None:
            with self._model_lock:
                self._deployed = cand
            return True
        staging = self.checkpoint_path.with_name(self.checkpoint_path.name + ".candidate")
        try:
            cand.save(staging)
            loaded = TraversabilityModel.load(staging, expected=cand.config)
            if not loaded.outputs_finite(probe):
                raise ValueError("reloaded candidate gives non-finite outputs on the probe batch")
            os.replace(staging, self.checkpoint_path)
            fsync_dir(self.checkpoint_path.parent)
        except (OSError, ValueError, RuntimeError):
            if staging.exists():
                staging.unlink()
            return False
        with self._model_lock:
            self._deployed = loaded
        return True

    def stats(self) -> dict[str, Any]:
        """Counters, memory size and the largest replay draw so far."""
        with self._lock:
            return {
                **self.counts,
                "memory": len(self.memory),
                "max_replay_drawn": self.max_replay_drawn,
                "pending": 0 if self._pending is None else len(self._pending),
            }
