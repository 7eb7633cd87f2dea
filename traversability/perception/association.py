"""Causal association of foot contacts with what the camera saw before touchdown.

Paper, Sec. III-B and Eq. (paper_causal_sample): a sample pairs contact k's outcome with
the descriptor of a visual observation taken at ``t_v <= t_td``. For a touchdown location
the system selects "the most recent feature map that (i) precedes touchdown, (ii) is at
most 5 s old, and (iii) contains a projected patch footprint covering the same 5 cm
contact-association cell".

Each frame's patch footprints (4 corners deprojected at the patch's median depth, see
:mod:`traversability.perception.footprints`) are rasterised onto a world-fixed 5 cm lattice in odom;
where several patches of one frame cover a cell, the patch whose footprint centre is
nearest the cell centre owns it. The history is bounded in time and in frame count.
A frame stamped after a touchdown is never returned for it, whatever order frames arrive in.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from traversability.perception.footprints import rasterize_quads


@dataclass(frozen=True)
class AssociationConfig:
    """``cell_m``: association lattice; ``max_age_s``: oldest usable frame before touchdown;
    ``max_lookup_delay_s``: how long after a frame a lookup may still ask for it (the
    stance duration: outcomes arrive at liftoff); ``max_frames``: hard cap on history."""

    cell_m: float = 0.05
    max_age_s: float = 5.0
    max_lookup_delay_s: float = 2.0
    max_frames: int = 32

    def __post_init__(self) -> None:
        if self.cell_m <= 0:
            raise ValueError(f"AssociationConfig.cell_m must be > 0, got {self.cell_m}")
        if self.max_age_s < 0 or self.max_lookup_delay_s < 0:
            raise ValueError("AssociationConfig.max_age_s and max_lookup_delay_s must be >= 0")
        if self.max_frames < 1:
            raise ValueError(f"AssociationConfig.max_frames must be >= 1, got {self.max_frames}")


@dataclass(frozen=True)
class AssociationMatch:
    """The descriptor chosen for a touchdown, with where it came from."""

    descriptor: np.ndarray  # (D,) float32
    frame_stamp_s: float
    patch_index: int
    #: planar distance (m) from the camera to the patch's footprint centre; NaN if the frame gave no camera position
    view_distance_m: float = float("nan")


@dataclass
class _Frame:
    stamp_s: float
    keys: np.ndarray  # sorted int64 cell keys
    patch_of_key: np.ndarray  # (K,) patch index owning each key
    features: np.ndarray  # (P, D) float32
    distance_m: np.ndarray | None = None  # (P,) camera-to-patch planar distance


def _cell_key(ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    return (ix.astype(np.int64) << 32) + (iy.astype(np.int64) & 0xFFFFFFFF)


class AssociationHistory:
    """Bounded history of patch footprints on the 5 cm lattice, with causal lookups."""

    def __init__(self, config: AssociationConfig = AssociationConfig()) -> None:
        self.config = config
        self._frames: list[_Frame] = []  # sorted by stamp
        self._newest_s = -np.inf

    def __len__(self) -> int:
        return len(self._frames)

    @property
    def stamps_s(self) -> list[float]:
        return [f.stamp_s for f in self._frames]

    def add_frame(
        self,
        stamp_s: float,
        corners_odom: np.ndarray,
        features: np.ndarray,
        valid: np.ndarray | None = None,
        camera_xy=None,
    ) -> int:
        """Register one frame: patch corners (P, 4, 2 or 3) in odom and descriptors (P, D).

        ``camera_xy`` (the camera's odom x, y) lets each match report its view distance.

        Returns the number of lattice cells the frame covers.
        """
        corners = np.asarray(corners_odom, dtype=np.float64)
        feats = np.asarray(features, dtype=np.float32)
        if corners.ndim != 3 or corners.shape[1] != 4 or corners.shape[2] not in (2, 3):
            raise ValueError(f"corners_odom must be (P, 4, 2|3), got {corners.shape}")
        if feats.ndim != 2 or feats.shape[0] != corners.shape[0]:
            raise ValueError(f"features must be (P, D) with P = {corners.shape[0]}, got {feats.shape}")
        if not np.isfinite(stamp_s):
            raise ValueError(f"stamp_s must be finite, got {stamp_s}")
        xy = corners[:, :, :2].copy()
        if valid is not None:
            xy[~np.asarray(valid, dtype=bool)] = np.nan
        res = self.config.cell_m
        finite = np.all(np.isfinite(xy), axis=(1, 2))
        if finite.any():
            lo = np.floor(xy[finite].reshape(-1, 2).min(axis=0) / res).astype(np.int64)
            hi = np.floor(xy[finite].reshape(-1, 2).max(axis=0) / res).astype(np.int64) + 1
            q, ix, iy = rasterize_quads(xy, lo * res, res, tuple((hi - lo + 1).tolist()))
            gx, gy = ix + lo[0], iy + lo[1]
            centre = xy.mean(axis=1)  # NaN rows belong to invalid patches, which cover no cell
            d2 = ((gx + 0.5) * res - centre[q, 0]) ** 2 + ((gy + 0.5) * res - centre[q, 1]) ** 2
            keys = _cell_key(gx, gy)
            order = np.lexsort((d2, keys))  # by key, nearest patch first
            keys, q = keys[order], q[order]
            first = np.ones(len(keys), dtype=bool)
            first[1:] = keys[1:] != keys[:-1]
            keys, q = keys[first], q[first]
        else:
            keys, q = np.zeros(0, np.int64), np.zeros(0, np.int64)
        dist = None
        if camera_xy is not None:
            cam = np.asarray(camera_xy, dtype=np.float64).reshape(2)
            dist = np.hypot(*(xy.mean(axis=1) - cam).T).astype(np.float32)
        frame = _Frame(float(stamp_s), keys, q.astype(np.int32), feats, dist)
        i = bisect.bisect_right(self.stamps_s, frame.stamp_s)
        self._frames.insert(i, frame)
        self._newest_s = max(self._newest_s, frame.stamp_s)
        self._prune()
        return int(len(keys))

    def _prune(self) -> None:
        horizon = self._newest_s - self.config.max_age_s - self.config.max_lookup_delay_s
        self._frames = [f for f in self._frames if f.stamp_s >= horizon]
        if len(self._frames) > self.config.max_frames:
            self._frames = self._frames[-self.config.max_frames :]

    def lookup(self, x: float, y: float, t_touchdown_s: float) -> AssociationMatch | None:
        """Descriptor of the newest frame with ``t_td - max_age <= stamp <= t_td`` whose
        footprints cover the 5 cm cell of (x, y); ``None`` if there is none."""
        found = self.lookup_views(x, y, t_touchdown_s, max_views=1)
        return found[0] if found else None

    def lookup_views(self, x: float, y: float, t_touchdown_s: float, max_views: int = 1) -> list[AssociationMatch]:
        """Up to ``max_views`` qualifying frames for a touchdown, newest first.

        ``max_views=1`` is the paper's rule (the most recent frame). More views pair the same
        contact with earlier, farther views of the same cell, all taken before touchdown.
        """
        if max_views < 1:
            raise ValueError(f"max_views must be >= 1, got {max_views}")
        res = self.config.cell_m
        key = _cell_key(np.array([int(np.floor(x / res))]), np.array([int(np.floor(y / res))]))[0]
        out: list[AssociationMatch] = []
        for f in reversed(self._frames):
            if f.stamp_s > t_touchdown_s:
                continue
            if t_touchdown_s - f.stamp_s > self.config.max_age_s:
                break
            j = np.searchsorted(f.keys, key)
            if j < len(f.keys) and f.keys[j] == key:
                patch = int(f.patch_of_key[j])
                d = float("nan") if f.distance_m is None else float(f.distance_m[patch])
                out.append(
                    AssociationMatch(
                        descriptor=f.features[patch].copy(),
                        frame_stamp_s=f.stamp_s,
                        patch_index=patch,
                        view_distance_m=d,
                    )
                )
                if len(out) >= max_views:
                    break
        return out

    def clear(self) -> None:
        self._frames.clear()
        self._newest_s = -np.inf
