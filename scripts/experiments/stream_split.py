"""How a stream recording is cut and ordered (paper, Sec. IV-C): contiguous surface phases,
cyclic surface orders (each surface first once), and the block partition of a recording into
the initial fit data, the anchor, the stream and the per-surface test sets."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from traversability.learning.dataset import SampleSet


@dataclass(frozen=True)
class Phase:
    surface: str
    start: int  # first stream index
    end: int  # one past the last


def stream_phases(stream: SampleSet) -> list[Phase]:
    """Contiguous surface blocks of the stream, in order; a surface may form only one block."""
    surf = np.asarray(stream.surface).astype(str)
    if len(surf) == 0:
        raise ValueError("the stream is empty")
    cuts = np.flatnonzero(surf[1:] != surf[:-1]) + 1
    starts, ends = np.r_[0, cuts], np.r_[cuts, len(surf)]
    phases = [Phase(str(surf[a]), int(a), int(b)) for a, b in zip(starts, ends)]
    names = [p.surface for p in phases]
    if len(set(names)) != len(names):
        raise ValueError(f"each surface must form one contiguous stream phase; phases in order are {names}")
    return phases


def reorder_stream(stream: SampleSet, order: Sequence[str]) -> SampleSet:
    """The same phases (each kept in its recorded order) concatenated in another surface order."""
    by_name = {p.surface: p for p in stream_phases(stream)}
    if sorted(order) != sorted(by_name):
        raise ValueError(f"order {list(order)} must be a permutation of the stream's surfaces {sorted(by_name)}")
    return SampleSet.concatenate([stream[np.arange(by_name[s].start, by_name[s].end)] for s in order])


def stream_orders(stream: SampleSet, n_orders: int) -> list[list[str]]:
    """The recorded order first, then its cyclic rotations (distinct surface orders)."""
    names = [p.surface for p in stream_phases(stream)]
    if not 1 <= n_orders <= len(names):
        raise ValueError(f"--stream-orders must lie in 1..{len(names)} for {len(names)} phases, got {n_orders}")
    return [names[k:] + names[:k] for k in range(n_orders)]


def _block_partition(
    n: int, keys: np.ndarray, fractions: Sequence[float], block: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """Cut ``n`` time-ordered rows into blocks of ~``block`` (never inside one key) and deal
    the blocks to partitions, each block to the one furthest below its target share."""
    starts = [0]
    for i in range(block, n, block):
        j = i
        while j < n and keys[j] == keys[j - 1]:
            j += 1
        if j < n and j > starts[-1]:
            starts.append(j)
    bounds = list(zip(starts, starts[1:] + [n]))
    frac = np.asarray(fractions, float)
    filled, parts = np.zeros(len(frac)), [[] for _ in frac]
    for b in rng.permutation(len(bounds)):
        k = int(np.argmax(np.where(frac > 0, (frac * n - filled) / np.maximum(frac * n, 1e-12), -np.inf)))
        a, e = bounds[b]
        parts[k].extend(range(a, e))
        filled[k] += e - a
    return [np.sort(np.asarray(p, dtype=np.int64)) for p in parts]


def split_recording(
    samples: SampleSet,
    initial_surface: str = "floor",
    order: Sequence[str] | None = None,
    initial_fractions: Sequence[float] = (0.6, 0.2, 0.2),
    stream_fraction: float = 0.75,
    block: int = 40,
    seed: int = 0,
):
    """Benchmark parts from one mixed recording (e.g. a ``collect`` run), by surface meta.

    Contacts are put in touchdown order; each surface's sequence is cut into blocks of
    ~``block`` consecutive contacts (so neighbouring, correlated contacts stay on one
    side) and the blocks are dealt out: the initial surface's to (initial fit, anchor,
    test) by ``initial_fractions``, every other surface's to (stream, test) by
    ``stream_fraction``. The stream concatenates the surfaces' stream blocks in ``order``
    (default: order of first appearance), each in time order. Returns
    ``(initial, anchor, stream, tests)``. The test sets are held out of everything but,
    unlike separate acquisitions, come from the same walk.
    """
    if not 0.0 < stream_fraction < 1.0 or block < 1:
        raise ValueError(
            f"split_recording needs 0 < stream_fraction < 1 and block >= 1, got {stream_fraction}, {block}"
        )
    srt = samples[np.argsort(np.asarray(samples.stamp_s, float), kind="stable")]
    surf = srt.surface.astype(str)
    names = list(dict.fromkeys(surf.tolist()))
    if initial_surface not in names:
        raise ValueError(f"initial surface {initial_surface!r} is not in the recording's surfaces {names}")
    new = [n for n in names if n != initial_surface]
    order = list(order) if order is not None else new
    if sorted(order) != sorted(new) or not new:
        raise ValueError(f"order {order} must be a permutation of the new surfaces {new}")
    rng = np.random.default_rng(seed)
    keys = np.char.add(np.char.add(srt.session_id.astype(str), "|"), np.round(srt.stamp_s, 6).astype(str))
    tests: dict[str, SampleSet] = {}
    streams: dict[str, SampleSet] = {}
    for name in [initial_surface] + new:
        rows = np.flatnonzero(surf == name)
        fr = initial_fractions if name == initial_surface else (stream_fraction, 1.0 - stream_fraction)
        parts = [rows[p] for p in _block_partition(len(rows), keys[rows], fr, block, rng)]
        if any(len(p) == 0 for p in parts):
            raise ValueError(f"surface {name!r} has too few contacts ({len(rows)}) for blocks of {block}")
        if name == initial_surface:
            initial, anchor, tests[name] = (srt[p] for p in parts)
        else:
            streams[name], tests[name] = srt[parts[0]], srt[parts[1]]
    return initial, anchor, SampleSet.concatenate([streams[n] for n in order]), tests
