"""Recent-buffer partition, near-duplicate rejection and the bounded replay memory (Sec. III-D).

* :func:`is_validation` assigns a sample to recent validation or recent training by a
  stable hash (BLAKE2b) of ``f"{session_id}|{round(stamp_s, 6)}"``: the same in every
  process and run, and every contact of one touchdown stamp (several feet) lands in the
  same partition by construction.
* :class:`DescriptorIndex` holds unit-normalised descriptors so that a new one with
  cosine similarity > 0.995 to any stored one can be rejected as a near-duplicate.
* :class:`SlipMemory` is the online memory (<= 1000 samples), stratified over planar
  foot-slip quantiles: bin edges are the deciles (``n_bins``) of every slip seen so far,
  each bin has an equal share of the capacity (spare shares of short bins go to fuller
  ones), and a bin only evicts its own members. Each slip band, the high-slip tail
  included, thus keeps its share exactly instead of by chance, and newcomers only
  displace members of their own band. (Equal shares over equal-frequency bins do not
  over-represent the tail; they guarantee it is not lost.) :meth:`SlipMemory.draw` takes
  the bounded replay set of Eq. (paper_replay_set), spread evenly over the same bins.
"""

from __future__ import annotations

import hashlib

import numpy as np

#: index of planar foot slip in every (N, 5) indicator array
SLIP = 0


def partition_key(session_id: str, stamp_s: float) -> str:
    """The text hashed by :func:`is_validation` (stamp rounded to the microsecond)."""
    return f"{session_id}|{round(float(stamp_s), 6)!r}"


def is_validation(session_id: str, stamp_s: float, val_fraction: float = 0.2) -> bool:
    """True when the (session, stamp) hashes into the recent-validation share."""
    if not 0.0 <= val_fraction <= 1.0:
        raise ValueError(f"val_fraction must lie in [0, 1], got {val_fraction}")
    digest = hashlib.blake2b(partition_key(session_id, stamp_s).encode("utf-8"), digest_size=8).digest()
    return int.from_bytes(digest, "big") / 2.0**64 < val_fraction


def _unit(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    n = np.linalg.norm(x, axis=-1, keepdims=True)
    return x / np.where(n > 0, n, 1.0)


class DescriptorIndex:
    """Unit descriptors of stored samples, growable, for the cosine near-duplicate test."""

    def __init__(self, dim: int, capacity: int = 256) -> None:
        self._u = np.zeros((max(int(capacity), 1), int(dim)))
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def add(self, x: np.ndarray) -> None:
        if self._n == len(self._u):
            self._u = np.concatenate([self._u, np.zeros_like(self._u)])
        self._u[self._n] = _unit(x)
        self._n += 1

    def reset(self, X: np.ndarray | None = None) -> None:
        self._n = 0
        if X is not None and len(X):
            if len(X) > len(self._u):
                self._u = np.zeros((len(X), self._u.shape[1]))
            self._u[: len(X)] = _unit(X)
            self._n = len(X)

    def max_cosine(self, x: np.ndarray) -> float:
        """Largest cosine similarity of ``x`` to a stored descriptor (-inf when empty)."""
        if self._n == 0:
            return -np.inf
        return float(np.max(self._u[: self._n] @ _unit(x)))


class SlipMemory:
    """Bounded online memory, stratified over planar-slip quantiles; rows are sample indices.

    The memory stores rows of caller-owned arrays (descriptor, y, c) by copying them, so
    it never depends on the caller keeping its buffers. ``seed`` drives every eviction
    and draw.
    """

    def __init__(self, dim: int, capacity: int = 1000, n_bins: int = 10, seed: int = 0, history: int = 20000) -> None:
        if capacity <= 0 or n_bins <= 0 or history <= 0:
            raise ValueError(
                f"SlipMemory needs positive capacity, n_bins and history; got {capacity}, {n_bins}, {history}"
            )
        self.capacity, self.n_bins = int(capacity), int(n_bins)
        self._rng = np.random.default_rng(seed)
        self.X = np.zeros((0, int(dim)), dtype=np.float32)
        self.Y = np.zeros((0, 5))
        self.C = np.zeros((0, 5))
        # slips seen so far, kept as a bounded reservoir for the quantile edges
        self._slips = np.zeros(0)
        self._seen = 0
        self._history = int(history)

    def __len__(self) -> int:
        return len(self.X)

    def _note_slips(self, slips: np.ndarray) -> None:
        room = max(self._history - len(self._slips), 0)
        self._slips = np.concatenate([self._slips, slips[:room]])
        self._seen += len(slips[:room])
        for s in slips[room:]:  # classic reservoir once the history is full
            self._seen += 1
            j = int(self._rng.integers(self._seen))
            if j < self._history:
                self._slips[j] = s

    def edges(self) -> np.ndarray:
        """Interior bin edges: the slip quantiles 1/n_bins, ..., (n_bins-1)/n_bins of all slips seen."""
        if len(self._slips) == 0:
            return np.zeros(0)
        return np.quantile(self._slips, np.arange(1, self.n_bins) / self.n_bins)

    def bins(self, Y: np.ndarray | None = None, C: np.ndarray | None = None) -> np.ndarray:
        """Slip bin of each row (memory rows by default); rows without slip confidence go to bin 0."""
        Y = self.Y if Y is None else Y
        C = self.C if C is None else C
        slip = np.where(C[:, SLIP] > 0, Y[:, SLIP], -np.inf)
        return np.searchsorted(self.edges(), slip, side="right")

    @staticmethod
    def _shares(counts: np.ndarray, total: int) -> np.ndarray:
        """Equal shares of ``total`` over the bins, spare shares of small bins handed on."""
        take = np.zeros_like(counts)
        left = int(min(total, counts.sum()))
        while left > 0:
            open_ = np.flatnonzero(take < counts)
            share = max(left // len(open_), 1)
            for b in open_:
                add = int(min(share, counts[b] - take[b], left))
                take[b] += add
                left -= add
                if left == 0:
                    break
        return take

    def add(self, X: np.ndarray, Y: np.ndarray, C: np.ndarray) -> None:
        """Consolidate a block of samples; evict within over-full slip bins to stay <= capacity."""
        X, Y, C = np.asarray(X, np.float32), np.asarray(Y, np.float64), np.asarray(C, np.float64)
        if len(X) == 0:
            return
        slips = Y[:, SLIP][C[:, SLIP] > 0]
        self._note_slips(slips[np.isfinite(slips)])
        self.X = np.concatenate([self.X, X])
        self.Y = np.concatenate([self.Y, Y])
        self.C = np.concatenate([self.C, C])
        if len(self.X) <= self.capacity:
            return
        b = self.bins()
        counts = np.bincount(b, minlength=self.n_bins)
        keep_n = self._shares(counts, self.capacity)
        keep = np.concatenate(
            [
                self._rng.choice(np.flatnonzero(b == k), int(keep_n[k]), replace=False)
                for k in range(len(counts))
                if keep_n[k] > 0
            ]
        )
        keep.sort()
        self.X, self.Y, self.C = self.X[keep], self.Y[keep], self.C[keep]

    def draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Indices of up to ``n`` memory rows, spread evenly over the slip bins, without repeats."""
        if n <= 0 or len(self) == 0:
            return np.zeros(0, dtype=np.int64)
        b = self.bins()
        counts = np.bincount(b, minlength=self.n_bins)
        take = self._shares(counts, int(n))
        out = [
            rng.choice(np.flatnonzero(b == k), int(take[k]), replace=False) for k in range(len(counts)) if take[k] > 0
        ]
        return np.sort(np.concatenate(out)).astype(np.int64)


def replay_set(memory: SlipMemory, offline, config, rng: np.random.Generator, dim: int, everything: bool = False):
    """Replay set (X, Y, C) of Eq. (paper_replay_set) beside a recent block: <= ``config.replay_max``
    rows drawn from ``memory`` and the ``offline`` (X, Y, C) samples (``replay_scope`` ``bounded``;
    offline rows take ``offline_fraction`` and fill what the memory cannot supply), or every memory
    and offline row (``consolidate``, or ``everything``: a refit candidate's data). ``config``: a
    :class:`~traversability.continual.config.ContinualConfig`; the caller holds the memory's lock."""
    empty = (np.zeros((0, dim), np.float32), np.zeros((0, 5)), np.zeros((0, 5)))
    if not config.uses_replay and not everything:
        return empty
    if everything or config.replay_scope == "consolidate":
        parts = [(memory.X, memory.Y, memory.C)] + ([offline] if offline is not None else [])
        return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))
    if config.replay_max == 0:
        return empty
    n_offline = 0 if offline is None else len(offline[0])
    share = config.replay_max - int(round(config.replay_max * config.offline_fraction))
    n_mem = min(len(memory), share if n_offline else config.replay_max)
    n_off = min(config.replay_max - n_mem, n_offline)
    idx = memory.draw(n_mem, rng)
    parts = [(memory.X[idx], memory.Y[idx], memory.C[idx])]
    if n_off:
        j = np.sort(rng.choice(n_offline, n_off, replace=False))
        parts.append(tuple(a[j] for a in offline))
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))
