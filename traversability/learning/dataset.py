"""Training samples, their append-only shard storage, and the grouped offline split.

A sample (paper, Sec. III-B) links a pre-contact visual descriptor to the five contact
indicators ``y`` and their confidences ``c``, with metadata: session id, touchdown stamp,
foot, touchdown position (x, y), the ground-truth surface name and the view distance (planar
camera-to-patch distance of the frame the descriptor came from; NaN in shards written before
it was recorded). Surface and view distance are for evaluation only and never training inputs.

Storage: :class:`ShardWriter` buffers samples and writes each full buffer as one
``shard_NNNNNN.npz`` through a temporary file and a rename, so a writer killed at any
moment leaves only complete shards (a left-over temporary file is ignored at load).

Split (Sec. III-C, Table I): 70 / 15 / 15, grouped so that samples sharing a
(session, touchdown stamp) or an identical descriptor stay in one partition.
"""

from __future__ import annotations

import io
import os
import re
import zipfile
import zlib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from common.atomic import write_bytes_atomic
from traversability.contacts.indicators import N_INDICATORS

FEET: tuple[str, ...] = ("FL", "FR", "RL", "RR")
SHARD_PATTERN = re.compile(r"^shard_(\d{6})\.npz$")
_FIELDS = ("X", "Y", "C", "session_id", "stamp_s", "foot", "x", "y", "surface", "view_distance_m")
#: fields a shard may lack (older shards): filled with NaN
_OPTIONAL = ("view_distance_m",)


@dataclass(frozen=True)
class SampleSet:
    """Samples as arrays: X (N, D) float32, Y and C (N, 5), and per-sample metadata (N,)."""

    X: np.ndarray
    Y: np.ndarray
    C: np.ndarray
    session_id: np.ndarray
    stamp_s: np.ndarray
    foot: np.ndarray
    x: np.ndarray
    y: np.ndarray
    surface: np.ndarray
    view_distance_m: np.ndarray | None = None  #: (N,) metres; None: unknown (NaN)

    def __post_init__(self) -> None:
        n = len(self.X)
        if self.view_distance_m is None:
            object.__setattr__(self, "view_distance_m", np.full(n, np.nan))
        if np.ndim(self.X) != 2:
            raise ValueError(f"SampleSet.X must be (N, D), got shape {np.shape(self.X)}")
        for name in ("Y", "C"):
            if np.shape(getattr(self, name)) != (n, N_INDICATORS):
                raise ValueError(f"SampleSet.{name} must be ({n}, {N_INDICATORS}), got {np.shape(getattr(self, name))}")
        for name in _FIELDS[3:]:
            if np.shape(getattr(self, name)) != (n,):
                raise ValueError(f"SampleSet.{name} must be ({n},), got {np.shape(getattr(self, name))}")

    def __len__(self) -> int:
        return len(self.X)

    def __getitem__(self, idx: np.ndarray | slice | Sequence[int]) -> "SampleSet":
        if isinstance(idx, (int, np.integer)):
            idx = [int(idx)]
        return SampleSet(**{f.name: getattr(self, f.name)[idx] for f in fields(self)})

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X, Y, C): the only parts a model trains on."""
        return self.X, self.Y, self.C

    @classmethod
    def concatenate(cls, parts: Sequence["SampleSet"]) -> "SampleSet":
        if not parts:
            raise ValueError("SampleSet.concatenate needs at least one part")
        dims = {p.X.shape[1] for p in parts}
        if len(dims) > 1:
            raise ValueError(f"cannot concatenate sample sets of descriptor widths {sorted(dims)}")
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)})


class ShardWriter:
    """Append-only writer of ``shard_NNNNNN.npz`` files (context manager).

    Numbering continues after the shards already in ``out_dir``. Each shard is complete
    on disk before it has its final name.
    """

    def __init__(self, out_dir: str | os.PathLike, shard_size: int = 256) -> None:
        if shard_size <= 0:
            raise ValueError(f"ShardWriter.shard_size must be positive, got {shard_size}")
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.shard_size = int(shard_size)
        existing = [int(m.group(1)) for p in self.out_dir.iterdir() if (m := SHARD_PATTERN.match(p.name))]
        self._next = max(existing, default=-1) + 1
        self._buf: dict[str, list] = {k: [] for k in _FIELDS}
        self._dim: int | None = None
        self.written: list[Path] = []

    def __len__(self) -> int:
        """Samples buffered and not yet on disk."""
        return len(self._buf["X"])

    def append(
        self,
        descriptor: np.ndarray,
        y: np.ndarray,
        c: np.ndarray,
        session_id: str,
        stamp_s: float,
        foot: str | int,
        x: float,
        y_pos: float,
        surface: str = "",
        view_distance_m: float = float("nan"),
    ) -> None:
        """Buffer one sample; writes a shard when the buffer is full."""
        d = np.asarray(descriptor, dtype=np.float32).reshape(-1)
        yv = np.asarray(y, dtype=np.float64).reshape(-1)
        cv = np.asarray(c, dtype=np.float64).reshape(-1)
        if self._dim is None:
            self._dim = d.size
        if d.size != self._dim or d.size == 0:
            raise ValueError(f"descriptor has {d.size} values; this writer's descriptors have {self._dim}")
        if not np.all(np.isfinite(d)):
            raise ValueError("descriptor contains non-finite values")
        if yv.size != N_INDICATORS or cv.size != N_INDICATORS:
            raise ValueError(f"y and c must have {N_INDICATORS} values, got {yv.size} and {cv.size}")
        if not np.all((cv >= 0) & (cv <= 1)):
            raise ValueError(f"confidences must lie in [0, 1], got {cv.tolist()}")
        if not np.all(np.isfinite(yv[cv > 0])):
            raise ValueError(f"y must be finite where c > 0, got y={yv.tolist()}, c={cv.tolist()}")
        if isinstance(foot, (int, np.integer)):
            if not 0 <= int(foot) < len(FEET):
                raise ValueError(f"foot index must be in 0..{len(FEET) - 1}, got {foot}")
            foot = FEET[int(foot)]
        for k, v in zip(
            _FIELDS,
            (
                d,
                yv,
                cv,
                str(session_id),
                float(stamp_s),
                str(foot),
                float(x),
                float(y_pos),
                str(surface),
                float(view_distance_m),
            ),
        ):
            self._buf[k].append(v)
        if len(self) >= self.shard_size:
            self.flush()

    def flush(self) -> Path | None:
        """Write the buffered samples as the next shard (nothing when empty)."""
        if len(self) == 0:
            return None
        arrays = {
            "X": np.stack(self._buf["X"]).astype(np.float32),
            "Y": np.stack(self._buf["Y"]),
            "C": np.stack(self._buf["C"]),
            "session_id": np.asarray(self._buf["session_id"], dtype=str),
            "stamp_s": np.asarray(self._buf["stamp_s"], dtype=np.float64),
            "foot": np.asarray(self._buf["foot"], dtype=str),
            "x": np.asarray(self._buf["x"], dtype=np.float64),
            "y": np.asarray(self._buf["y"], dtype=np.float64),
            "surface": np.asarray(self._buf["surface"], dtype=str),
            "view_distance_m": np.asarray(self._buf["view_distance_m"], dtype=np.float64),
        }
        bio = io.BytesIO()
        np.savez(bio, **arrays)
        path = write_bytes_atomic(self.out_dir / f"shard_{self._next:06d}.npz", bio.getvalue())
        self._next += 1
        self._buf = {k: [] for k in _FIELDS}
        self.written.append(path)
        return path

    def close(self) -> None:
        self.flush()

    def __enter__(self) -> "ShardWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def shard_paths(dir_or_dirs: str | os.PathLike | Iterable[str | os.PathLike]) -> list[Path]:
    """Complete shards under one or several folders (searched recursively), sorted."""
    dirs = [dir_or_dirs] if isinstance(dir_or_dirs, (str, os.PathLike)) else list(dir_or_dirs)
    out: list[Path] = []
    for d in dirs:
        d = Path(d)
        if not d.is_dir():
            raise FileNotFoundError(f"sample folder {d} does not exist")
        out.extend(sorted(p for p in d.rglob("shard_*.npz") if SHARD_PATTERN.match(p.name)))
    return out


def _load_shard(path: Path) -> SampleSet:
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _FIELDS if k not in z.files and k not in _OPTIONAL]
            if missing:
                raise ValueError(f"lacks {missing}")
            return SampleSet(**{k: z[k] for k in _FIELDS if k in z.files})
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise ValueError(f"shard {path} cannot be read: {type(exc).__name__}: {exc}") from exc


def nonfinite_rows(samples: SampleSet) -> np.ndarray:
    """Indices of rows with a non-finite descriptor, a confidence outside [0, 1], or a
    non-finite indicator where its confidence is > 0 (rows :class:`ShardWriter` refuses)."""
    X = np.asarray(samples.X)
    Y = np.asarray(samples.Y, dtype=np.float64)
    C = np.asarray(samples.C, dtype=np.float64)
    bad = ~np.all(np.isfinite(X), axis=1)
    bad |= ~np.all((C >= 0) & (C <= 1), axis=1)
    bad |= np.any((C > 0) & ~np.isfinite(Y), axis=1)
    return np.flatnonzero(bad)


def load_samples_counted(
    dir_or_dirs: str | os.PathLike | Iterable[str | os.PathLike], drop_nonfinite: bool = False
) -> tuple[SampleSet, int]:
    """All samples of the complete shards under the folder(s), in shard order, and how many
    non-finite rows (:func:`nonfinite_rows`) were dropped.

    Every unreadable shard is named in one ``ValueError``; a non-finite row is a ``ValueError``
    naming its shard and row unless ``drop_nonfinite``.
    """
    paths = shard_paths(dir_or_dirs)
    if not paths:
        raise FileNotFoundError(f"no shard_NNNNNN.npz files under {dir_or_dirs}")
    parts, errors, dropped = [], [], 0
    for p in paths:
        try:
            part = _load_shard(p)
        except ValueError as exc:
            errors.append(str(exc))
            continue
        bad = nonfinite_rows(part)
        if len(bad) and not drop_nonfinite:
            raise ValueError(
                f"shard {p} row {int(bad[0])} holds a non-finite descriptor or indicator "
                f"({len(bad)} such rows in this shard); pass --drop-nonfinite to skip them"
            )
        if len(bad):
            part, dropped = part[np.setdiff1d(np.arange(len(part)), bad)], dropped + len(bad)
        parts.append(part)
    if errors:
        raise ValueError(f"{len(errors)} of {len(paths)} shards unreadable: " + "; ".join(errors))
    return SampleSet.concatenate(parts), dropped


def load_samples(dir_or_dirs: str | os.PathLike | Iterable[str | os.PathLike]) -> SampleSet:
    """All samples of the complete shards under the folder(s), in shard order (see
    :func:`load_samples_counted`; non-finite rows are refused)."""
    return load_samples_counted(dir_or_dirs)[0]


def group_ids(samples: SampleSet, stamp_decimals: int = 6) -> np.ndarray:
    """Group label per sample: connected components of 'same (session, stamp)' and 'same descriptor'."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(samples)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    stamps = np.round(np.asarray(samples.stamp_s, dtype=np.float64), stamp_decimals)
    key_a = np.unique(
        np.char.add(np.char.add(samples.session_id.astype(str), "|"), stamps.astype(str)), return_inverse=True
    )[1].reshape(-1)
    desc = np.ascontiguousarray(samples.X)
    key_b = np.unique(
        desc.view(np.dtype((np.void, desc.dtype.itemsize * desc.shape[1]))).reshape(-1), return_inverse=True
    )[1].reshape(-1)
    na = key_a.max() + 1
    # bipartite graph: sample i -- key node (n + key_a[i]) and (n + na + key_b[i])
    rows = np.concatenate([np.arange(n), np.arange(n)])
    cols = np.concatenate([n + key_a, n + na + key_b])
    size = n + na + key_b.max() + 1
    graph = coo_matrix((np.ones(2 * n), (rows, cols)), shape=(size, size))
    _, labels = connected_components(graph, directed=False)
    return np.unique(labels[:n], return_inverse=True)[1].reshape(-1)


def grouped_split(
    samples: SampleSet, fractions: Sequence[float] = (0.7, 0.15, 0.15), seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Train / validation / test indices with whole groups per partition (Sec. III-C).

    Groups are visited in a seeded random order; each goes to the partition furthest
    below its target share, so the sample fractions are met to within one group.
    """
    frac = np.asarray(fractions, dtype=np.float64)
    if frac.shape != (3,) or np.any(frac < 0) or not np.isclose(frac.sum(), 1.0):
        raise ValueError(f"fractions must be three non-negative numbers summing to 1, got {tuple(fractions)}")
    groups = group_ids(samples)
    n_groups = int(groups.max()) + 1 if len(groups) else 0
    sizes = np.bincount(groups, minlength=n_groups)
    order = np.random.default_rng(seed).permutation(n_groups)
    target = frac * len(samples)
    filled = np.zeros(3)
    part_of_group = np.empty(n_groups, dtype=np.int64)
    for g in order:
        k = int(np.argmax(np.where(frac > 0, (target - filled) / np.maximum(target, 1e-12), -np.inf)))
        part_of_group[g] = k
        filled[k] += sizes[g]
    part = part_of_group[groups]
    return tuple(np.flatnonzero(part == k) for k in range(3))  # type: ignore[return-value]
