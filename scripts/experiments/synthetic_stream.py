"""Synthetic contact data for the stream benchmark and its tests (no simulator needed).

Each surface is a Gaussian cluster of descriptors (default 384-d) around its own centre;
a few latent factors move a descriptor inside its cluster and, through surface-specific
linear maps, the five indicators, so the within-surface variation is learnable and a
model fitted on one surface transfers imperfectly to the others. Slip and traction
depend on the surface the way friction would (low friction: more slip, less traction).
Pairs of feet touch down at one stamp, like a trot; a small share of descriptors is
repeated exactly, to exercise near-duplicate rejection.

The surface name is kept in each sample's ``surface`` meta for phases and reporting only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from traversability.learning.dataset import FEET, SampleSet

#: per-surface indicator means: slip (m), normal GRF (N), traction (-), CoT (-), loading rate (N/s)
_BASE = {"high": (0.010, 38.0, 0.32, 0.80, 900.0), "low": (0.016, 37.5, 0.27, 0.85, 820.0)}
#: within-surface spread of the indicators (same for every surface)
_SCALE = (0.0035, 1.9, 0.064, 0.08, 135.0)


@dataclass(frozen=True)
class SyntheticSurface:
    name: str
    friction: str = "low"  # "high" or "low"


DEFAULT_SURFACES: tuple[SyntheticSurface, ...] = (
    SyntheticSurface("floor", "high"),
    SyntheticSurface("grass", "low"),
    SyntheticSurface("textured_foam", "low"),
    SyntheticSurface("foam", "low"),
)


class SyntheticWorld:
    """Fixed cluster centres and indicator maps per surface, drawn from ``seed``."""

    def __init__(
        self,
        surfaces: Sequence[SyntheticSurface] = DEFAULT_SURFACES,
        dim: int = 384,
        n_latent: int = 4,
        seed: int = 0,
        spread: float = 0.35,
        shift: float = 0.6,
        separation: float = 3.0,
    ) -> None:
        rng = np.random.default_rng(seed)
        self.dim, self.n_latent = int(dim), int(n_latent)
        self.surfaces = {s.name: s for s in surfaces}
        shared_basis = rng.normal(size=(n_latent, dim)) / np.sqrt(dim)
        shared_map = rng.normal(size=(n_latent, 5))
        self._centre, self._basis, self._map, self._base = {}, {}, {}, {}
        for s in surfaces:
            self._centre[s.name] = rng.normal(size=dim) / np.sqrt(dim) * separation
            self._basis[s.name] = shared_basis + shift * rng.normal(size=(n_latent, dim)) / np.sqrt(dim)
            self._map[s.name] = shared_map + shift * rng.normal(size=(n_latent, 5))
            base = np.array(_BASE[s.friction]) + 0.3 * np.array(_SCALE) * rng.normal(size=5)
            self._base[s.name] = base
        self.spread = float(spread)

    def sample(
        self,
        surface: str,
        n: int,
        session_id: str,
        rng: np.random.Generator,
        t0: float = 0.0,
        duplicate_rate: float = 0.0,
    ) -> SampleSet:
        """``n`` contacts on ``surface``, two feet per stamp, stamps 0.25 s apart from ``t0``."""
        if surface not in self.surfaces:
            raise ValueError(f"unknown synthetic surface {surface!r}; known: {sorted(self.surfaces)}")
        z = rng.normal(size=(n, self.n_latent))
        X = (
            self._centre[surface]
            + z @ self._basis[surface]
            + rng.normal(size=(n, self.dim)) * (self.spread / np.sqrt(self.dim))
        )
        dup = np.flatnonzero(rng.random(n) < duplicate_rate)
        dup = dup[dup > 0]
        X[dup] = X[dup - 1]
        base = self._base[surface]
        scale = np.array(_SCALE)
        Y = base + (z @ self._map[surface]) * scale + rng.normal(size=(n, 5)) * scale * 0.3
        Y[:, 0] = np.abs(Y[:, 0])
        C = rng.uniform(0.3, 1.0, size=(n, 5))
        stamps = t0 + 0.25 * (np.arange(n) // 2)
        feet = np.array([FEET[(i % 2) * 3 if (i // 2) % 2 == 0 else 1 + (i % 2)] for i in range(n)])
        return SampleSet(
            X=X.astype(np.float32),
            Y=Y,
            C=C,
            session_id=np.full(n, session_id),
            stamp_s=stamps,
            foot=feet,
            x=rng.uniform(0, 30, n),
            y=rng.uniform(0, 20, n),
            surface=np.full(n, surface),
        )


def make_study_sets(
    seed: int = 0,
    dim: int = 384,
    n_initial: int = 600,
    n_anchor: int = 400,
    n_stream: Sequence[int] = (300, 290, 370),
    n_test: int = 200,
    surfaces: Sequence[SyntheticSurface] = DEFAULT_SURFACES,
    duplicate_rate: float = 0.03,
    **world: float,
) -> dict[str, object]:
    """Initial (first surface), anchor, ordered stream over the others, and per-surface tests.

    Returns ``{"initial", "anchor", "stream", "tests": {surface: SampleSet}}``; every part is
    its own session, so no test or anchor contact shares a stamp with a training one.
    ``world``: :class:`SyntheticWorld` keywords (spread, shift, separation).
    """
    if len(n_stream) != len(surfaces) - 1:
        raise ValueError(f"n_stream needs one size per new surface ({len(surfaces) - 1}), got {len(n_stream)}")
    world = SyntheticWorld(surfaces, dim=dim, seed=seed, **world)
    rng = np.random.default_rng([seed, 1])
    first = surfaces[0].name
    initial = world.sample(first, n_initial, "initial", rng, duplicate_rate=duplicate_rate)
    anchor = world.sample(first, n_anchor, "anchor", rng)
    parts, t = [], 0.0
    for s, n in zip(surfaces[1:], n_stream):
        parts.append(world.sample(s.name, int(n), "stream", rng, t0=t, duplicate_rate=duplicate_rate))
        t += 0.25 * (int(n) // 2 + 1)
    tests = {s.name: world.sample(s.name, n_test, f"test_{s.name}", rng) for s in surfaces}
    return {"initial": initial, "anchor": anchor, "stream": SampleSet.concatenate(parts), "tests": tests}
