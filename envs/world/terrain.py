"""Build the PyBullet world of a scenario: few static meshes, one friction per surface.

The ground is the ground-truth grid of :class:`envs.world.groundtruth.GroundTruth` (0.1 m cells):
flat cells of one surface are merged greedily into rectangles (each inside one texture
tile, so UVs stay in [0, 1]), cells with elevation keep their own two triangles, and every
vertex takes its height from the shared corner-height grid, so neighbouring surfaces meet
without steps. Each surface becomes a handful of static bodies (Bullet caps the vertices
of one shape) with the surface's lateral friction; the feet carry friction 1.0, so the
contact's friction is the surface's (Bullet multiplies the two).

Example::

    world = build_world(load_scenario("paper_sim"))
    world.ground_truth.surface_at(10.0, 10.0)   # 'ice'
    world.close()

:func:`build_flat_world` is the other kind of world: one flat plane of one friction around
the origin (``go2trav walk --friction`` and the controller tests), with a
:class:`FlatGround` answering the same ground-truth questions.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from envs.world.groundtruth import GroundTruth
from envs.world.scenario import Scenario
from envs.world.sim import add_flat_ground
from envs.world.textures import make_texture

#: Bullet's per-shape vertex cap is 8192 (B3_MAX_NUM_VERTICES); stay well below it.
_MAX_QUADS_PER_BODY = 1800


@dataclass(frozen=True)
class TerrainConfig:
    """How the terrain is discretised and rendered."""

    cell_m: float = 0.1
    texture_px: int = 256
    wall_color: tuple[float, float, float, float] = (0.35, 0.35, 0.38, 1.0)


@dataclass
class World:
    """A built world: the physics client, the terrain bodies and the ground truth.

    ``scenario`` is None for a flat world (:func:`build_flat_world`), whose ground truth is
    a :class:`FlatGround`."""

    client_id: int
    scenario: Scenario | None
    ground_truth: "GroundTruth | FlatGround"
    body_surface: dict[int, str]
    wall_bodies: tuple[int, ...]
    build_s: float
    textures: dict[str, np.ndarray]
    owns_client: bool = False

    def surface_of_body(self, body_id: int) -> str | None:
        """Surface name of a terrain body (None for walls or other bodies)."""
        return self.body_surface.get(int(body_id))

    def friction_of_body(self, body_id: int) -> float:
        """Lateral friction PyBullet holds for a body's base."""
        return float(p.getDynamicsInfo(int(body_id), -1, physicsClientId=self.client_id)[1])

    def close(self) -> None:
        if self.owns_client and p.isConnected(self.client_id):
            p.disconnect(self.client_id)

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _greedy_rectangles(key: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Merge equal non-negative keys of a 2-D grid into rectangles (ix0, iy0, ix1, iy1), ends exclusive."""
    nx, ny = key.shape
    used = key < 0
    rects = []
    for iy in range(ny):
        ix = 0
        row_used, row_key = used[:, iy], key[:, iy]
        while ix < nx:
            if row_used[ix]:
                ix += 1
                continue
            k = row_key[ix]
            ex = ix + 1
            while ex < nx and not row_used[ex] and row_key[ex] == k:
                ex += 1
            ey = iy + 1
            while ey < ny and np.all(key[ix:ex, ey] == k) and not used[ix:ex, ey].any():
                ey += 1
            used[ix:ex, iy:ey] = True
            rects.append((ix, iy, ex, ey))
            ix = ex
    return rects


def _surface_quads(gt: GroundTruth, label: int, period_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Quads (Q, 4, 3) and their UVs (Q, 4, 2) covering the cells of one surface."""
    H = gt.vertex_heights
    cx, cy = gt.cell_x, gt.cell_y
    mine = gt.labels == label
    flat = np.ptp(np.stack([H[:-1, :-1], H[1:, :-1], H[:-1, 1:], H[1:, 1:]]), axis=0) < 1e-9
    # Key for merging: same texture tile and same height (quantised to 0.1 mm).
    tx = np.floor((np.arange(gt.nx) + 0.5) * cx / period_m).astype(np.int64)
    ty = np.floor((np.arange(gt.ny) + 0.5) * cy / period_m).astype(np.int64)
    hq = np.round(H[:-1, :-1] * 1e4).astype(np.int64)
    _, hid = np.unique(hq, return_inverse=True)
    key = (tx[:, None] * (ty.max() + 1) + ty[None, :]) * (hid.max() + 1) + hid.reshape(hq.shape)
    key = np.where(mine & flat, key, -1)
    quads = []
    for ix0, iy0, ix1, iy1 in _greedy_rectangles(key):
        quads.append((ix0, iy0, ix1, iy1))
    for ix, iy in zip(*np.nonzero(mine & ~flat)):
        quads.append((ix, iy, ix + 1, iy + 1))
    if not quads:
        return np.zeros((0, 4, 3)), np.zeros((0, 4, 2))
    q = np.array(quads, dtype=np.int64)
    # corners in order 00, 10, 11, 01
    ixs = np.stack([q[:, 0], q[:, 2], q[:, 2], q[:, 0]], axis=1)
    iys = np.stack([q[:, 1], q[:, 1], q[:, 3], q[:, 3]], axis=1)
    xyz = np.stack([ixs * cx, iys * cy, H[ixs, iys]], axis=-1)
    # UVs relative to the texture tile holding the quad's first cell
    tile0 = np.stack([np.floor((q[:, 0] + 0.5) * cx / period_m), np.floor((q[:, 1] + 0.5) * cy / period_m)], 1)
    uv = (xyz[:, :, :2] / period_m) - tile0[:, None, :]
    return xyz, uv


def _mesh_arrays(xyz: np.ndarray, uv: np.ndarray):
    n = len(xyz)
    verts = xyz.reshape(-1, 3)
    uvs = uv.reshape(-1, 2)
    base = (np.arange(n) * 4)[:, None]
    tri = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]], axis=1).reshape(-1)
    # Per-quad normal from the two triangles (their average); upward.
    nrm = np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 3] - xyz[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True) + 1e-12
    normals = np.repeat(nrm, 4, axis=0)
    return verts.tolist(), tri.astype(int).tolist(), uvs.tolist(), normals.tolist()


class FlatGround:
    """Ground truth of a flat plane (z = 0) of one surface, named ``flat_mu<friction>``.

    Answers what :class:`~envs.world.groundtruth.GroundTruth` answers for a scenario, for
    scalars (plain Python values) and arrays alike; the plane is favourable everywhere."""

    def __init__(self, friction: float) -> None:
        self.friction = float(friction)
        self.name = f"flat_mu{friction:g}"
        self.surface_names = (self.name,)

    def surface_at(self, x, y):
        return self.name if np.ndim(x) == 0 else np.full(np.shape(x), self.name, dtype=object)

    def friction_at(self, x, y):
        return self.friction if np.ndim(x) == 0 else np.full(np.shape(x), self.friction)

    def favorable_at(self, x, y):
        return True if np.ndim(x) == 0 else np.ones(np.shape(x), dtype=bool)

    def height_at(self, x, y):
        return 0.0 if np.ndim(x) == 0 else np.zeros(np.shape(x))


def build_flat_world(friction: float, client_id: int | None = None, half_extent_m: float = 50.0) -> World:
    """A flat plane of lateral friction ``friction`` (top face z = 0, ``half_extent_m`` around
    the origin) in a PyBullet client (DIRECT if new); see :func:`envs.world.sim.add_flat_ground`."""
    t0 = time.perf_counter()
    owns = client_id is None
    cid = p.connect(p.DIRECT) if owns else int(client_id)
    try:
        body = add_flat_ground(cid, friction, half_extent_m)
    except BaseException:
        if owns:
            p.disconnect(cid)
        raise
    gt = FlatGround(friction)
    return World(
        client_id=cid,
        scenario=None,
        ground_truth=gt,
        body_surface={body: gt.name},
        wall_bodies=(),
        build_s=time.perf_counter() - t0,
        textures={},
        owns_client=owns,
    )


#: (scenario, config) -> what :func:`_terrain_meshes` returns, for the latest few scenarios
_MESHES: dict[tuple[str, TerrainConfig], tuple] = {}


def _terrain_meshes(scenario: Scenario, gt: GroundTruth, config: TerrainConfig) -> tuple:
    """Per surface label: its name, texture image and the mesh lists of its bodies.

    Pure functions of the scenario and the config, so a process builds them once per scenario
    (trials and campaigns build the same world for every trial) and hands every world the same
    lists (PyBullet only reads them) and the same read-only texture images.
    """
    key = (repr(scenario), config)  # a scenario holds dicts: its repr, not its hash, is the key
    hit = _MESHES.get(key)
    if hit is None:
        out = []
        for label, name in enumerate(gt.surface_names):
            surf = scenario.surfaces[name]
            img = make_texture(surf.texture, config.texture_px)
            img.setflags(write=False)
            xyz, uv = _surface_quads(gt, label, surf.texture.period_m)
            chunks = tuple(
                _mesh_arrays(xyz[k : k + _MAX_QUADS_PER_BODY], uv[k : k + _MAX_QUADS_PER_BODY])
                for k in range(0, len(xyz), _MAX_QUADS_PER_BODY)
            )
            out.append((name, img, chunks))
        if len(_MESHES) >= 4:
            _MESHES.clear()
        hit = _MESHES[key] = tuple(out)
    return hit


def build_world(scenario: Scenario, client_id: int | None = None, config: TerrainConfig = TerrainConfig()) -> World:
    """Create the terrain and walls of ``scenario`` in a PyBullet client (DIRECT if new)."""
    t0 = time.perf_counter()
    owns = client_id is None
    cid = p.connect(p.DIRECT) if owns else int(client_id)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    gt = GroundTruth(scenario, cell_m=config.cell_m)
    tex_dir = Path(tempfile.mkdtemp(prefix="go2trav_tex_"))
    body_surface: dict[int, str] = {}
    textures: dict[str, np.ndarray] = {}
    try:
        for label, (name, img, chunks) in enumerate(_terrain_meshes(scenario, gt, config)):
            surf = scenario.surfaces[name]
            textures[name] = img
            tex_path = tex_dir / f"{label:02d}_{name}.png"
            cv2.imwrite(str(tex_path), img[:, :, ::-1])
            tex_id = p.loadTexture(str(tex_path), physicsClientId=cid)
            for verts, idx, uvs, normals in chunks:
                col = p.createCollisionShape(
                    p.GEOM_MESH, vertices=verts, indices=idx, flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=cid
                )
                vis = p.createVisualShape(
                    p.GEOM_MESH,
                    vertices=verts,
                    indices=idx,
                    uvs=uvs,
                    normals=normals,
                    rgbaColor=[1, 1, 1, 1],
                    physicsClientId=cid,
                )
                body = p.createMultiBody(0, col, vis, physicsClientId=cid)
                p.changeVisualShape(body, -1, textureUniqueId=tex_id, physicsClientId=cid)
                p.changeDynamics(
                    body,
                    -1,
                    lateralFriction=surf.friction,
                    spinningFriction=0.0,
                    rollingFriction=0.0,
                    restitution=0.0,
                    physicsClientId=cid,
                )
                body_surface[body] = name
        walls = []
        for w in scenario.walls:
            x0, y0, x1, y1 = w.rect
            # from the lowest ground under the footprint to w.height above its highest, so a wall
            # on a slope or a bump stands on the ground everywhere (on flat ground: w.height tall)
            gx, gy = np.meshgrid(
                *(np.linspace(a, b, max(2, int(np.ceil((b - a) / 0.05)) + 1)) for a, b in ((x0, x1), (y0, y1)))
            )
            under = gt.height_at(gx.ravel(), gy.ravel())
            low, high = float(np.min(under)), float(np.max(under))
            tall = high - low + w.height
            half = [(x1 - x0) / 2, (y1 - y0) / 2, tall / 2]
            base_z = low
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=half, rgbaColor=list(config.wall_color), physicsClientId=cid
            )
            walls.append(
                p.createMultiBody(
                    0, col, vis, basePosition=[(x0 + x1) / 2, (y0 + y1) / 2, base_z + tall / 2], physicsClientId=cid
                )
            )
    except BaseException:
        if owns:
            p.disconnect(cid)
        raise
    finally:
        # PyBullet read every texture at loadTexture: the files are not needed past this point, and
        # an interrupted run (Ctrl-C, kill) would leave the folder behind in TMPDIR
        shutil.rmtree(tex_dir, ignore_errors=True)
    return World(
        client_id=cid,
        scenario=scenario,
        ground_truth=gt,
        body_surface=body_surface,
        wall_bodies=tuple(walls),
        build_s=time.perf_counter() - t0,
        textures=textures,
        owns_client=owns,
    )
