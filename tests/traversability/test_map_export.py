"""Exports: Nav2 map_server pair parsed back (resolution, origin, values), PNGs."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from traversability.mapping.gridmap import INDICATORS, GridMapConfig, TraversabilityGridMap
from traversability.mapping.map_export import (
    UNKNOWN_TRINARY,
    export_nav2,
    export_pngs,
    load_nav2,
)

P = len(INDICATORS)


def _map_with_cells(values):
    """A 2 x 2 m window; ``values`` maps odom (x, y) -> score (all properties), variance 0."""
    m = TraversabilityGridMap(GridMapConfig(size_m=2.0, lethal_tau=0.1), center_xy=(5.0, 7.0))
    quads, mus = [], []
    for (x, y), s in values.items():
        quads.append(np.array([[x - 0.02, y - 0.02], [x + 0.02, y - 0.02], [x + 0.02, y + 0.02],
                               [x - 0.02, y + 0.02]]))
        mus.append(np.full(P, s))
    m.integrate_frame(np.stack(quads), np.stack(mus), np.zeros((len(mus), P)), 1.0)
    return m


CELLS = {(4.05, 6.05): 0.9, (5.55, 7.95): 0.05, (4.35, 7.25): 0.5, (5.95, 6.15): 0.0995,
         (4.15, 6.95): 1.0 - 50 / 255}


def test_nav2_pair_parses_back_with_resolution_origin_and_values(tmp_path):
    m = _map_with_cells(CELLS)
    pgm, yml = export_nav2(m, tmp_path, "trav")
    assert pgm.read_bytes().startswith(b"P5")
    meta = yaml.safe_load(yml.read_text())
    assert meta["image"] == "trav.pgm" and meta["mode"] == "trinary" and meta["negate"] == 0
    assert meta["resolution"] == pytest.approx(0.1)
    assert meta["origin"] == pytest.approx([4.0, 6.0, 0.0])
    assert meta["occupied_thresh"] == pytest.approx(0.9)
    nav = load_nav2(yml)
    nx, ny = m.shape
    assert nav.image.shape == (ny, nx)
    tau = m.tau()
    known = np.isfinite(tau)
    assert np.array_equal(np.isnan(nav.cost), ~known)
    assert np.all(nav.image.T[:, ::-1][~known] == UNKNOWN_TRINARY)
    np.testing.assert_allclose(nav.cost[known], 1.0 - tau[known], atol=1.5 / 255)
    # map_server's reading: lethal cells occupied, unknown unknown
    assert np.array_equal(nav.occupancy == 100, m.lethal_mask())
    assert np.all(nav.occupancy[~known] == -1)
    ix, iy, _ = m.cell_of(np.array([4.05, 6.05]))
    assert nav.occupancy[ix, iy] == 0  # cost 0.1 < free_thresh
    # the first PGM row is the top of the map: the cell at y = 7.95 lies in row 0
    jx, jy, _ = m.cell_of(np.array([5.55, 7.95]))
    assert jy == ny - 1 and nav.image[0, jx] == nav.image.T[:, ::-1][jx, jy] < 26
    # a known cell whose grey level would be 205 is moved off the unknown value
    kx, ky, _ = m.cell_of(np.array([4.15, 6.95]))
    assert known[kx, ky] and np.isfinite(nav.cost[kx, ky])


def test_nav2_raw_mode_and_argument_errors(tmp_path):
    m = _map_with_cells(CELLS)
    _, yml = export_nav2(m, tmp_path, "raw", mode="raw")
    nav = load_nav2(yml)
    tau = m.tau()
    known = np.isfinite(tau)
    np.testing.assert_allclose(nav.cost[known], 1.0 - tau[known], atol=0.005 + 1e-9)
    assert np.all(nav.occupancy[~known] == -1) and nav.mode == "raw"
    with pytest.raises(ValueError, match="mode"):
        export_nav2(m, tmp_path, "x", mode="scale")
    with pytest.raises(ValueError, match="free_thresh"):
        export_nav2(m, tmp_path, "x", free_thresh=0.3)
    with pytest.raises(ValueError, match="name"):
        export_nav2(m, tmp_path, "a/b")


def test_pngs_for_tau_and_every_property(tmp_path):
    import cv2

    m = _map_with_cells(CELLS)
    paths = export_pngs(m, tmp_path / "png", include_variance=True)
    assert set(paths) == {"tau"} | {f"mean_{p}" for p in INDICATORS} | {f"var_{p}" for p in INDICATORS}
    for path in paths.values():
        img = cv2.imread(str(path))
        assert img is not None and img.shape[0] > 100
        # the unknown grey (0.8 -> 204) fills most of this mostly unobserved map
        assert np.mean(np.all(img == 204, axis=2)) > 0.2
