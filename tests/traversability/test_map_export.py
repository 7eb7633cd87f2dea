"""Exports: Nav2 map_server pair parsed back (resolution, origin, values), PNGs."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from traversability.mapping.gridmap import INDICATORS, GridMapConfig, TraversabilityGridMap
from traversability.mapping.map_export import (
    UNKNOWN_TRINARY,
    _read_pgm,
    export_nav2,
    export_pngs,
    load_nav2,
    raw_lethal_value,
)

P = len(INDICATORS)


def _map_with_cells(values):
    """A 2 x 2 m window; ``values`` maps odom (x, y) -> score (all properties), variance 0."""
    m = TraversabilityGridMap(GridMapConfig(size_m=2.0, lethal_tau=0.1), center_xy=(5.0, 7.0))
    quads, mus = [], []
    for (x, y), s in values.items():
        quads.append(np.array([[x - 0.02, y - 0.02], [x + 0.02, y - 0.02], [x + 0.02, y + 0.02], [x - 0.02, y + 0.02]]))
        mus.append(np.full(P, s))
    m.integrate_frame(np.stack(quads), np.stack(mus), np.zeros((len(mus), P)), 1.0)
    return m


CELLS = {(4.05, 6.05): 0.9, (5.55, 7.95): 0.05, (4.35, 7.25): 0.5, (5.95, 6.15): 0.0995, (4.15, 6.95): 1.0 - 50 / 255}


def test_nav2_pair_parses_back_with_resolution_origin_and_values(tmp_path):
    m = _map_with_cells(CELLS)
    pgm, yml = export_nav2(m, tmp_path, "trav", mode="trinary")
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
    # rounding to 1/100, except lethal cells just above 1 - lethal_tau, lifted to the first lethal value
    nudged = m.lethal_mask() & (np.rint(100 * (1.0 - tau)) < raw_lethal_value(0.1))
    assert nudged.sum() == 1
    np.testing.assert_allclose(nav.cost[known & ~nudged], 1.0 - tau[known & ~nudged], atol=0.005 + 1e-9)
    assert np.all(nav.cost[nudged] == raw_lethal_value(0.1) / 100)
    assert np.all(nav.occupancy[~known] == -1) and nav.mode == "raw"
    with pytest.raises(ValueError, match="mode"):
        export_nav2(m, tmp_path, "x", mode="scale")
    with pytest.raises(ValueError, match="free_thresh"):
        export_nav2(m, tmp_path, "x", mode="trinary", free_thresh=0.3)
    with pytest.raises(ValueError, match="name"):
        export_nav2(m, tmp_path, "a/b")


def map_server_load(yaml_path):
    """Nav2 map_server's loading rule (nav2_map_server map_io.cpp, loadMapFromFile), written
    from its documentation independently of the exporter: OccupancyGrid values [ix, iy].

    shade = grey / 255 (a PGM has no alpha: opaque); occ = shade if negate else 1 - shade.
    trinary: occupied_thresh < occ -> 100, occ < free_thresh -> 0, else -1.
    scale: transparent -> -1, occupied_thresh < occ -> 100, occ < free_thresh -> 0, else
    rint((occ - free) / (occupied - free) * 100).  raw: v = round(255 shade); 0 <= v <= 100 -> v
    else -1 (negate and thresholds ignored).  Row 0 of the image is the top of the map."""
    meta = yaml.safe_load(yaml_path.read_text())
    grey = _read_pgm(yaml_path.parent / meta["image"]).astype(np.float64)
    shade = grey / 255.0
    occ = shade if meta["negate"] else 1.0 - shade
    hi, lo = meta["occupied_thresh"], meta["free_thresh"]
    mode = meta.get("mode", "trinary")
    if mode == "trinary":
        cells = np.where(hi < occ, 100, np.where(occ < lo, 0, -1))
    elif mode == "scale":
        cells = np.where(hi < occ, 100, np.where(occ < lo, 0, np.rint((occ - lo) / (hi - lo) * 100.0)))
    else:
        v = np.round(shade * 255.0)
        cells = np.where((v >= 0) & (v <= 100), v, -1)
    return cells.astype(np.int16)[::-1, :].T, meta


@pytest.mark.parametrize("lethal_tau", [0.1, 0.05])
def test_default_export_reads_back_in_map_server_as_graded_costs(tmp_path, lethal_tau):
    """Every mapped cell comes back as its cost (within one level of 1/100), every unknown cell
    as unknown, and the static layer's lethal threshold named in the YAML marks exactly the
    map's lethal cells."""
    rng = np.random.default_rng(0)
    cells = {
        (4.05 + 0.1 * i, 6.05 + 0.1 * j): float(rng.uniform())
        for i in range(20)
        for j in range(20)
        if rng.uniform() < 0.6
    }
    cells.update(CELLS)
    m = _map_with_cells(cells)
    _, yml = export_nav2(m, tmp_path, "trav", lethal_tau=lethal_tau)
    occ, meta = map_server_load(yml)
    assert meta["mode"] == "raw"
    tau = m.tau()
    known = np.isfinite(tau)
    assert known.sum() > 200 and (~known).sum() > 100
    assert np.all(occ[~known] == -1)
    assert np.all(occ[known] >= 0)
    np.testing.assert_allclose(occ[known] / 100.0, 1.0 - tau[known], atol=0.01 + 1e-9)
    threshold = raw_lethal_value(lethal_tau)
    assert f"lethal_cost_threshold: {threshold}" in yml.read_text()
    assert np.array_equal(occ >= threshold, m.lethal_mask(lethal_tau))
    # our reader agrees with map_server's rule
    assert np.array_equal(load_nav2(yml).occupancy, occ)


def test_trinary_export_in_map_server_loses_mid_costs(tmp_path):
    """The kept trinary option: map_server reads only lethal and low-cost cells, mid costs unknown."""
    m = _map_with_cells(CELLS)
    _, yml = export_nav2(m, tmp_path, "trav", mode="trinary")
    occ, _ = map_server_load(yml)
    tau = m.tau()
    known = np.isfinite(tau)
    assert np.all(occ[~known] == -1)
    assert np.array_equal(occ == 100, m.lethal_mask())
    mid = known & (1.0 - tau > 0.2) & ~m.lethal_mask()
    assert mid.any() and np.all(occ[mid] == -1)
    assert np.array_equal(load_nav2(yml).occupancy, occ)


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


def test_scale_mode_cannot_mark_unknown_in_a_pgm(tmp_path):
    """Why the default is raw, not scale: map_server's scale mode reads unknown only from a
    transparent alpha channel, which a PGM lacks, so the unknown grey comes back as a cost."""
    m = _map_with_cells(CELLS)
    _, yml = export_nav2(m, tmp_path, "trav", mode="trinary")
    yml.write_text(yml.read_text().replace("mode: trinary", "mode: scale"))
    occ, meta = map_server_load(yml)
    assert meta["mode"] == "scale"
    unknown = ~np.isfinite(m.tau())
    assert np.all(occ[unknown] >= 0)  # every never-observed cell reads as a cost
