"""Exports of a traversability map (issue 7, item 4): PNG figures and a Nav2 map pair.

* :func:`export_pngs`: tau and each property's mean layer, unknown cells in a distinct grey
  named in a legend, with a colour bar (odom metres on the axes).
* :func:`export_nav2` / :func:`load_nav2`: the map_server map format of ROS / Nav2
  (``nav2_map_server``, ``map_io.cpp``; format described at wiki.ros.org/map_server, "Map
  format"): a YAML file (``image``, ``mode``, ``resolution``, ``origin: [x, y, yaw]`` of the
  lower-left pixel, ``negate``, ``occupied_thresh``, ``free_thresh``; Nav2 requires every key
  in every mode) beside a binary PGM (P5) whose first row is the top (largest y) of the map.
  We write the cost ``1 - tau`` (unknown = never observed).

  ``mode: raw`` (default): pixel = round(100 cost) in 0..100, unknown = 255. map_server's raw
  rule passes a pixel value v <= 100 through as the OccupancyGrid value and reads v > 100 as
  unknown (-1), ignoring negate and both thresholds: every mapped cell arrives as a graded
  cost and every unknown cell as unknown. The costmap static layer keeps the grades when
  ``trinary_costmap: false`` (value / lethal_cost_threshold * 254, values >= the threshold
  lethal); the YAML names ``lethal_cost_threshold`` = :func:`raw_lethal_value`, and lethal
  cells are nudged by at most one level so that exactly the map's lethal mask reaches it.
  Why not ``scale``: it marks unknown only by a transparent alpha channel, which a PGM lacks
  (Nav2's map_saver switches to PNG for it), and rescales costs between the two thresholds.

  ``mode: trinary`` (``--nav2-mode trinary``): p = (255 - x) / 255 > occupied_thresh ->
  occupied, p < free_thresh -> free, otherwise unknown; unknown cells are written as 205
  (p = 0.196, map_saver's value) and no known cell uses 205. ``occupied_thresh = 1 -
  lethal_tau``, and pixels are nudged by at most one grey level so that "occupied" is exactly
  the map's lethal mask. map_server reads known cells with free_thresh <= cost <=
  occupied_thresh as unknown (most of a typical map); the grey levels still carry the graded
  cost for readers that use them (``load_nav2().cost``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.atomic import (
    save_figure_atomic,
    write_bytes_atomic,
    write_text_atomic,
)
from traversability.mapping.gridmap import INDICATORS, LayeredGrid

UNKNOWN_TRINARY = 205
UNKNOWN_RAW = 255
UNKNOWN_COLOR = "0.80"


def _plot_layer(
    values: np.ndarray,
    grid: LayeredGrid,
    title: str,
    cmap_name: str,
    label: str,
    path: Path,
    vmin: float = 0.0,
    vmax: float = 1.0,
) -> Path:
    import matplotlib
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    cmap = matplotlib.colormaps[cmap_name].with_extremes(bad=UNKNOWN_COLOR)
    nx, ny = grid.shape
    ox, oy = grid.origin_xy
    res = grid.resolution_m
    fig = Figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(
        np.ma.masked_invalid(values.T),
        origin="lower",
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        extent=(ox, ox + nx * res, oy, oy + ny * res),
        interpolation="nearest",
    )
    fig.colorbar(im, ax=ax, label=label, extend="both")
    ax.legend(
        handles=[Patch(facecolor=UNKNOWN_COLOR, edgecolor="k", label="unknown (never observed)")],
        loc="upper right",
        fontsize=8,
    )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    return save_figure_atomic(fig, path)


def export_pngs(
    grid: LayeredGrid, out_dir: str | os.PathLike, prefix: str = "", include_variance: bool = False
) -> dict[str, Path]:
    """Write ``tau.png`` and ``mean_<p>.png`` per property (and ``var_<p>.png`` if asked)."""
    out = Path(out_dir)
    paths = {"tau": _plot_layer(grid.tau(), grid, "traversability tau", "RdYlGn", "tau", out / f"{prefix}tau.png")}
    for p in INDICATORS:
        name = f"mean_{p}"
        paths[name] = _plot_layer(
            grid.layer(name), grid, f"{p} (score mean)", "viridis", "normalised score", out / f"{prefix}{name}.png"
        )
        if include_variance:
            v = grid.layer(f"var_{p}")
            vmax = float(np.nanmax(v)) if np.isfinite(v).any() and np.nanmax(v) > 0 else 1.0
            paths[f"var_{p}"] = _plot_layer(
                v, grid, f"{p} (score variance)", "magma", "variance", out / f"{prefix}var_{p}.png", vmax=vmax
            )
    return paths


NAV2_MODES = ("raw", "trinary")


def raw_lethal_value(lethal_tau: float) -> int:
    """Smallest raw value of a lethal cell (cost > 1 - lethal_tau): the static layer's
    ``lethal_cost_threshold`` that makes Nav2's lethal cells the map's lethal mask."""
    return min(100, math.floor(100.0 * (1.0 - lethal_tau) + 1e-9) + 1)


def _encode(cost: np.ndarray, lethal: np.ndarray, mode: str, lethal_tau: float) -> np.ndarray:
    """Pixels in map orientation [ix, iy] (uint8)."""
    known = np.isfinite(cost)
    c = np.clip(np.where(known, cost, 0.0), 0.0, 1.0)
    if mode == "raw":
        v = np.rint(100.0 * c)
        first_lethal = raw_lethal_value(lethal_tau)
        v = np.where(lethal, np.maximum(v, first_lethal), np.minimum(v, first_lethal - 1))
        return np.where(known, v, UNKNOWN_RAW).astype(np.uint8)
    x = np.rint(255.0 * (1.0 - c))
    # occupied (p > 1 - lethal_tau) <=> x < 255 lethal_tau; keep every pixel off the
    # threshold itself so that readers using '>' or '>=' agree
    last_lethal = math.ceil(255.0 * lethal_tau) - 1
    first_free = math.floor(255.0 * lethal_tau) + 1
    x = np.where(lethal, np.minimum(x, last_lethal), np.maximum(x, first_free))
    up = UNKNOWN_TRINARY + 1 if UNKNOWN_TRINARY - 1 < first_free else UNKNOWN_TRINARY - 1
    x = np.where(x == UNKNOWN_TRINARY, np.where(lethal, UNKNOWN_TRINARY - 1, up), x)
    return np.where(known, x, UNKNOWN_TRINARY).astype(np.uint8)


def export_nav2(
    grid: LayeredGrid,
    out_dir: str | os.PathLike,
    name: str = "traversability",
    mode: str = "raw",
    lethal_tau: float | None = None,
    free_thresh: float = 0.196,
) -> tuple[Path, Path]:
    """Write ``name.pgm`` (P5) and ``name.yaml`` for map_server; occupancy = 1 - tau."""
    if mode not in NAV2_MODES:
        raise ValueError(f"mode must be one of {list(NAV2_MODES)}, got {mode!r}")
    if not name or "/" in name or os.sep in name:
        raise ValueError(f"name must be a plain file stem, got {name!r}")
    thr = grid.config.lethal_tau if lethal_tau is None else float(lethal_tau)
    occupied_thresh = 1.0 - thr
    unknown_p = (255 - UNKNOWN_TRINARY) / 255.0
    if mode == "trinary" and not (0.0 <= free_thresh < unknown_p < occupied_thresh <= 1.0):
        raise ValueError(
            f"trinary thresholds must satisfy 0 <= free_thresh ({free_thresh}) < "
            f"{unknown_p:.4f} < occupied_thresh (1 - lethal_tau = {occupied_thresh})"
        )
    tau = grid.tau()
    pix = _encode(1.0 - tau, grid.lethal_mask(thr), mode, thr)
    img = np.ascontiguousarray(pix.T[::-1, :])  # rows: top (max y) first; columns: x
    h, w = img.shape
    header = f"P5\n# go2-traversability cost 1 - tau, {grid.resolution_m} m/pix\n{w} {h}\n255\n"
    out = Path(out_dir)
    pgm = write_bytes_atomic(out / f"{name}.pgm", header.encode("ascii") + img.tobytes())
    ox, oy = (float(v) for v in grid.origin_xy)
    note = (
        f"# raw: OccupancyGrid value = pixel = 100 (1 - tau), 255 = unknown; costmap static layer: "
        f"trinary_costmap: false, lethal_cost_threshold: {raw_lethal_value(thr)}\n"
        if mode == "raw"
        else ""
    )
    text = (
        f"{note}image: {name}.pgm\nmode: {mode}\nresolution: {grid.resolution_m!r}\n"
        f"origin: [{ox!r}, {oy!r}, 0.0]\nnegate: 0\n"
        f"occupied_thresh: {occupied_thresh!r}\nfree_thresh: {float(free_thresh)!r}\n"
    )
    yml = write_text_atomic(out / f"{name}.yaml", text)
    return pgm, yml


@dataclass(frozen=True)
class Nav2Map:
    """A map_server pair read back; arrays in map orientation [ix, iy]."""

    image: np.ndarray  # uint8 as stored (rows top to bottom)
    resolution_m: float
    origin: tuple[float, float, float]
    negate: int
    occupied_thresh: float
    free_thresh: float
    mode: str
    occupancy: np.ndarray  # int8 as map_server interprets it: -1, 0..100
    cost: np.ndarray  # float, p from the pixel (raw: value / 100); NaN unknown


def _read_pgm(path: Path) -> np.ndarray:
    data = path.read_bytes()
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end : end + 1].isspace():
            end += 1
        tokens.append(data[pos:end])
        pos = end
    if tokens[0] != b"P5" or int(tokens[3]) != 255:
        raise ValueError(f"{path}: expected an 8-bit binary PGM (P5, maxval 255)")
    w, h = int(tokens[1]), int(tokens[2])
    pixels = np.frombuffer(data[pos + 1 : pos + 1 + w * h], dtype=np.uint8)
    if pixels.size != w * h:
        raise ValueError(f"{path}: truncated, {pixels.size} of {w * h} pixels")
    return pixels.reshape(h, w)


def load_nav2(yaml_path: str | os.PathLike) -> Nav2Map:
    """Parse a map_server YAML + PGM pair and interpret it as map_server does."""
    import yaml

    yaml_path = Path(yaml_path)
    meta = yaml.safe_load(yaml_path.read_text(encoding="utf-8"))
    required = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
    missing = [k for k in required if k not in meta]
    if missing:
        raise ValueError(f"{yaml_path}: missing map_server key(s) {missing}")
    img_path = Path(meta["image"])
    img = _read_pgm(img_path if img_path.is_absolute() else yaml_path.parent / img_path)
    mode = str(meta.get("mode", "trinary"))
    x = img.T[:, ::-1].astype(np.float64)  # back to [ix, iy]
    occ_t, free_t = float(meta["occupied_thresh"]), float(meta["free_thresh"])
    if mode == "raw":
        occupancy = np.where(x <= 100, x, -1).astype(np.int8)
        cost = np.where(x <= 100, x / 100.0, np.nan)
    elif mode == "trinary":
        p = x / 255.0 if int(meta["negate"]) else (255.0 - x) / 255.0
        occupancy = np.where(p > occ_t, 100, np.where(p < free_t, 0, -1)).astype(np.int8)
        cost = np.where(x == UNKNOWN_TRINARY, np.nan, p)
    else:
        raise ValueError(f"{yaml_path}: mode {mode!r} is not read here (trinary or raw)")
    o = meta["origin"]
    return Nav2Map(
        image=img,
        resolution_m=float(meta["resolution"]),
        origin=(float(o[0]), float(o[1]), float(o[2])),
        negate=int(meta["negate"]),
        occupied_thresh=occ_t,
        free_thresh=free_t,
        mode=mode,
        occupancy=occupancy,
        cost=cost,
    )
