"""Procedural, seamless ground textures made deterministically from a seed (numpy + OpenCV).

Each kind has its own look and default palette so that a camera (and a colour/texture
descriptor) can tell surfaces apart; the seed varies the pattern and jitters the colour.
Every texture tiles seamlessly (periodic noise, integer wave vectors, wrapped drawing), so
the terrain can repeat it through UV coordinates instead of finer geometry.

``make_texture(spec, size_px=256) -> uint8 (size_px, size_px, 3)`` is pure: the same spec
gives the same bytes on every call.
"""

from __future__ import annotations

import cv2
import numpy as np

from envs.world.scenario import TEXTURE_KINDS, TextureSpec

#: default base colours (RGB) per kind
PALETTE: dict[str, tuple[int, int, int]] = {
    "tiles": (196, 190, 178),
    "noise": (170, 205, 230),
    "stripes": (214, 180, 110),
    "gravel": (110, 108, 104),
    "grass": (70, 140, 55),
    "checker": (180, 70, 60),
    "planks": (150, 100, 60),
}


def _periodic_noise(rng: np.random.Generator, n: int, sigma_px: float) -> np.ndarray:
    """Smooth noise in [-1, 1] that wraps around both image edges."""
    white = rng.standard_normal((n, n))
    f = np.fft.fftfreq(n)
    gain = np.exp(-2.0 * (np.pi * sigma_px) ** 2 * (f[:, None] ** 2 + f[None, :] ** 2))
    sm = np.real(np.fft.ifft2(np.fft.fft2(white) * gain)).astype(np.float32)  # circular blur
    sm -= sm.mean()
    return sm / (np.abs(sm).max() + 1e-9)


def _fractal(rng: np.random.Generator, n: int, sigmas: tuple[float, ...]) -> np.ndarray:
    out = np.zeros((n, n), np.float32)
    amp = 1.0
    for s in sigmas:
        out += amp * _periodic_noise(rng, n, s)
        amp *= 0.5
    return out / (np.abs(out).max() + 1e-9)


def _colourise(base: np.ndarray, shade: np.ndarray) -> np.ndarray:
    """Base colour (3,) modulated by a shade field in about [-1, 1]."""
    img = base[None, None, :] * (1.0 + 0.35 * shade[..., None])
    return np.clip(img, 0, 255).astype(np.uint8)


def _wrapped_circles(img: np.ndarray, centres: np.ndarray, radii: np.ndarray, colours: np.ndarray) -> None:
    n = img.shape[0]
    for (cx, cy), r, c in zip(centres, radii, colours):
        for dx in (-n, 0, n):
            for dy in (-n, 0, n):
                x, y = int(cx + dx), int(cy + dy)
                if -r <= x < n + r and -r <= y < n + r:
                    cv2.circle(img, (x, y), int(r), tuple(int(v) for v in c), -1, lineType=cv2.LINE_AA)


def _wrapped_lines(img: np.ndarray, p0: np.ndarray, p1: np.ndarray, colours: np.ndarray, width: int) -> None:
    n = img.shape[0]
    for a, b, c in zip(p0, p1, colours):
        for dx in (-n, 0, n):
            for dy in (-n, 0, n):
                cv2.line(
                    img,
                    (int(a[0] + dx), int(a[1] + dy)),
                    (int(b[0] + dx), int(b[1] + dy)),
                    tuple(int(v) for v in c),
                    width,
                    lineType=cv2.LINE_AA,
                )


def make_texture(spec: TextureSpec, size_px: int = 256) -> np.ndarray:
    """A seamless RGB texture (uint8, size_px x size_px x 3) for ``spec``."""
    if spec.kind not in TEXTURE_KINDS:
        raise ValueError(f"texture kind {spec.kind!r} is unknown (known: {', '.join(TEXTURE_KINDS)})")
    if size_px < 32 or size_px % 16:
        raise ValueError(f"size_px must be a multiple of 16 and >= 32, got {size_px}")
    n = size_px
    rng = np.random.default_rng(spec.seed * 7919 + TEXTURE_KINDS.index(spec.kind))
    base = np.array(spec.color if spec.color is not None else PALETTE[spec.kind], np.float32)
    if spec.color is None:
        base = np.clip(base * (1.0 + rng.uniform(-0.08, 0.08, 3)), 0, 255)
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    grain = _fractal(rng, n, (1.0, 2.0))

    if spec.kind == "tiles":
        tiles = int(rng.choice([4, 8]))
        step = n // tiles
        tile_shade = rng.uniform(-0.25, 0.25, (tiles, tiles)).astype(np.float32)
        shade = tile_shade[(yy // step).astype(int), (xx // step).astype(int)] + 0.15 * grain
        img = _colourise(base, shade)
        grout = ((xx % step) < 3) | ((yy % step) < 3)
        img[grout] = (base * 0.45).astype(np.uint8)
    elif spec.kind == "noise":
        shade = _fractal(rng, n, (24.0, 10.0, 4.0))
        img = _colourise(base, 0.8 * shade + 0.1 * grain)
    elif spec.kind == "stripes":
        kx, ky = int(rng.integers(3, 7)), int(rng.integers(0, 3))
        phase = 2 * np.pi * (kx * xx + ky * yy) / n
        warp = 0.8 * _periodic_noise(rng, n, 16.0)
        shade = 0.9 * np.sin(phase + warp) + 0.2 * grain
        img = _colourise(base, shade)
    elif spec.kind == "gravel":
        img = _colourise(base, 0.3 * grain)
        m = int(n * n / 90)
        centres = rng.uniform(0, n, (m, 2))
        radii = rng.uniform(1.5, 5.0, m) * n / 256
        tones = rng.uniform(0.5, 1.6, (m, 1))
        _wrapped_circles(img, centres, radii, np.clip(base[None, :] * tones, 0, 255))
    elif spec.kind == "grass":
        img = _colourise(base * 0.7, 0.3 * _fractal(rng, n, (12.0, 4.0)))
        m = int(n * n / 40)
        p0 = rng.uniform(0, n, (m, 2))
        ang = rng.normal(-np.pi / 2, 0.35, m)
        length = rng.uniform(4, 10, m) * n / 256
        p1 = p0 + np.stack([np.cos(ang), np.sin(ang)], 1) * length[:, None]
        tones = rng.uniform(0.7, 1.5, (m, 1)) * np.array([[0.9, 1.0, 0.8]])
        _wrapped_lines(img, p0, p1, np.clip(base[None, :] * tones, 0, 255), 1)
    elif spec.kind == "checker":
        k = int(rng.choice([2, 4]))
        step = n // (2 * k)
        cell = ((xx // step).astype(int) + (yy // step).astype(int)) % 2
        img = _colourise(base, 0.6 * (cell * 2 - 1) + 0.15 * grain)
    else:  # planks
        planks = int(rng.choice([4, 8]))
        step = n // planks
        row = (yy // step).astype(int)
        offs = rng.uniform(0, n, planks)[row]
        plank_shade = rng.uniform(-0.25, 0.25, planks)[row]
        grain_x = 2 * np.pi * 3 * ((xx + offs) % n) / n
        wood = 0.3 * np.sin(grain_x + 4 * _periodic_noise(rng, n, 6.0)) + plank_shade
        img = _colourise(base, wood)
        img[(yy % step) < 2] = (base * 0.4).astype(np.uint8)
    return np.ascontiguousarray(img)
