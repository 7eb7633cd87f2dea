"""Delta tau: how well the map separates favourable from unfavourable ground (issue 7, item 5).

Paper Sec. IV reports Delta tau = E[tau | favourable] - E[tau | unfavourable] (sim 0.2991).
Our protocol: only mapped cells (finite tau) that a ground-truth surface covers count, and
cells within ``border_m`` of a change of surface label are excluded (the map blurs across
borders by a footprint's size). Averages are taken within each surface and run first, then
over runs per surface, then over the surfaces of each class, so a large surface or a long
run does not dominate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy import ndimage

#: label raster value for cells with no ground-truth surface
NO_LABEL = -1


@dataclass(frozen=True)
class DeltaTauResult:
    """Delta tau with the per-surface means it came from (NaN where a class is unseen)."""

    delta_tau: float
    tau_favorable: float
    tau_unfavorable: float
    #: label -> mean over runs of the per-run surface mean
    per_surface: dict[int, float]
    #: label -> cells used, summed over runs
    cells_per_surface: dict[int, int]
    #: per run: label -> mean tau on that surface in that run
    per_run: list[dict[int, float]] = field(default_factory=list)

    def to_dict(self, names: Mapping[int, str] | None = None) -> dict:
        """JSON-ready; surfaces keyed by ``names[label]`` where given."""
        key = (lambda lab: names.get(lab, str(lab))) if names else str
        nan2none = lambda v: None if not math.isfinite(v) else float(v)  # noqa: E731
        return {
            "delta_tau": nan2none(self.delta_tau),
            "tau_favorable": nan2none(self.tau_favorable),
            "tau_unfavorable": nan2none(self.tau_unfavorable),
            "per_surface_tau": {key(k): nan2none(v) for k, v in self.per_surface.items()},
            "cells_per_surface": {key(k): int(v) for k, v in self.cells_per_surface.items()},
        }


def label_raster(
    origin_xy: Sequence[float],
    shape: tuple[int, int],
    resolution_m: float,
    regions: Sequence[tuple[int, Sequence[float] | np.ndarray]],
    default_label: int = NO_LABEL,
) -> np.ndarray:
    """Ground-truth surface label of every cell centre, int (nx, ny), on a map's grid.

    ``regions`` are ``(label, geometry)`` painted in order (later ones cover earlier ones,
    as scenario patches do); a geometry is a rectangle ``(x0, y0, x1, y1)`` or a polygon
    ``(K, 2)`` (even-odd rule). Cells no region covers get ``default_label`` (e.g. the
    scenario's default surface).
    """
    nx, ny = int(shape[0]), int(shape[1])
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ValueError(f"resolution_m must be positive, got {resolution_m}")
    px = float(origin_xy[0]) + (np.arange(nx) + 0.5) * resolution_m
    py = float(origin_xy[1]) + (np.arange(ny) + 0.5) * resolution_m
    X, Y = np.meshgrid(px, py, indexing="ij")
    out = np.full((nx, ny), int(default_label), dtype=np.int64)
    for k, (label, geom) in enumerate(regions):
        g = np.asarray(geom, dtype=np.float64)
        if g.shape == (4,):
            x0, y0, x1, y1 = g
            inside = (X >= min(x0, x1)) & (X < max(x0, x1)) & (Y >= min(y0, y1)) & (Y < max(y0, y1))
        elif g.ndim == 2 and g.shape[1] == 2 and len(g) >= 3:
            inside = np.zeros((nx, ny), dtype=bool)
            for (ax, ay), (bx, by) in zip(g, np.roll(g, -1, axis=0)):
                crosses = (ay > Y) != (by > Y)
                with np.errstate(divide="ignore", invalid="ignore"):
                    xc = ax + (Y - ay) * (bx - ax) / (by - ay)
                inside ^= crosses & (X < xc)
        else:
            raise ValueError(f"region {k}: geometry must be (x0, y0, x1, y1) or (K >= 3, 2), got {g.shape}")
        out[inside] = int(label)
    return out


def interior_mask(labels: np.ndarray, border_m: float, resolution_m: float) -> np.ndarray:
    """Labelled cells whose centre is at least ``border_m`` from any cell of another label.

    The distance of a cell centre to the border is the Euclidean distance to the nearest
    differently labelled cell centre minus half a cell; the raster edge is not a border.
    """
    lab = np.asarray(labels)
    if lab.ndim != 2:
        raise ValueError(f"label raster must be 2-D, got shape {lab.shape}")
    if not (math.isfinite(border_m) and border_m >= 0):
        raise ValueError(f"border_m must be >= 0, got {border_m}")
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ValueError(f"resolution_m must be positive, got {resolution_m}")
    out = np.zeros(lab.shape, dtype=bool)
    for value in np.unique(lab):
        if value == NO_LABEL:
            continue
        inside = lab == value
        if border_m == 0 or inside.all():
            out |= inside
            continue
        dist = ndimage.distance_transform_edt(inside, sampling=resolution_m) - 0.5 * resolution_m
        out |= inside & (dist >= border_m - 1e-9)
    return out


def delta_tau(
    tau_maps: Sequence[np.ndarray] | np.ndarray,
    label_rasters: Sequence[np.ndarray] | np.ndarray,
    favorable_by_label: Mapping[int, bool],
    border_m: float = 0.2,
    resolution_m: float = 0.1,
) -> DeltaTauResult:
    """Delta tau over one or several runs.

    ``tau_maps`` and ``label_rasters``: one (nx, ny) array each per run (or a single 2-D
    array each), on the same grid; labels are ints, ``NO_LABEL`` (-1) outside every surface.
    ``favorable_by_label`` maps every label that occurs to True/False.
    """
    taus = (
        [np.asarray(tau_maps, dtype=np.float64)]
        if np.ndim(tau_maps) == 2
        else [np.asarray(t, dtype=np.float64) for t in tau_maps]
    )
    labs = [np.asarray(label_rasters)] if np.ndim(label_rasters) == 2 else [np.asarray(x) for x in label_rasters]
    if len(taus) != len(labs) or not taus:
        raise ValueError(f"need one label raster per tau map, got {len(taus)} maps and {len(labs)} rasters")
    per_run: list[dict[int, float]] = []
    cells: dict[int, int] = {}
    for r, (t, lab) in enumerate(zip(taus, labs)):
        if t.shape != lab.shape:
            raise ValueError(f"run {r}: tau map {t.shape} and label raster {lab.shape} differ")
        if not np.issubdtype(lab.dtype, np.integer):
            raise ValueError(f"run {r}: label raster must hold integers, got {lab.dtype}")
        unknown = sorted(set(np.unique(lab).tolist()) - set(favorable_by_label) - {NO_LABEL})
        if unknown:
            raise ValueError(f"run {r}: labels {unknown} are missing from favorable_by_label")
        use = interior_mask(lab, border_m, resolution_m) & np.isfinite(t)
        run: dict[int, float] = {}
        for value in np.unique(lab[use]):
            sel = use & (lab == value)
            run[int(value)] = float(t[sel].mean())
            cells[int(value)] = cells.get(int(value), 0) + int(sel.sum())
        per_run.append(run)
    per_surface = {
        lab_: float(np.mean([run[lab_] for run in per_run if lab_ in run]))
        for lab_ in sorted({k for run in per_run for k in run})
    }

    def class_mean(fav: bool) -> float:
        vals = [v for k, v in per_surface.items() if bool(favorable_by_label[k]) is fav]
        return float(np.mean(vals)) if vals else float("nan")

    tf, tu = class_mean(True), class_mean(False)
    return DeltaTauResult(
        delta_tau=tf - tu,
        tau_favorable=tf,
        tau_unfavorable=tu,
        per_surface=per_surface,
        cells_per_surface=cells,
        per_run=per_run,
    )
