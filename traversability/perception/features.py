"""Frozen visual backbones: an RGB image in, a grid of patch descriptors out.

Paper, Sec. III-A: a frozen DINOv3 ViT-S/16 turns the image, resized to 576 x 576, into a
36 x 36 grid of 384-d patch tokens. Every backbone here keeps that contract (the
:class:`Backbone` protocol) and returns a :class:`FeatureGrid`: the descriptors plus the
:class:`~traversability.perception.footprints.PatchGrid` that says which pixels of the *original*
image each descriptor covers, so ``footprints.deproject_patch_corners`` can use the camera
frame's depth and intrinsics unchanged.

Two backbones:

- :class:`TextureBackbone` (the default): weight-free and deterministic; per-patch colour
  statistics (RGB, L*a*b*, HSV), oriented-derivative energies, gradient-orientation histograms, local binary
  pattern histograms and colour histograms, each pooled over the patch and over
  neighbourhoods of 3 x 3, 5 x 5 and 7 x 7 patches (an 8 x 8 px patch alone carries little
  texture). 384 dims from a 288 x 288 image; a few milliseconds per frame on one core.
- :class:`traversability.perception.dino.DINOv3Backbone`: the paper's backbone through ``transformers``
  (install the ``dino`` extra and provide weights; see that module).

Example::

    backbone = make_backbone("texture")   # traversability.perception.backbones
    out = backbone(frame.rgb)            # out.features: (36, 36, 384) float32
    corners, valid = deproject_patch_corners(frame.depth_m, frame.K, frame.T_odom_cam,
                                             out.patch_grid)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

from traversability.perception.footprints import PatchGrid


@dataclass(frozen=True)
class FeatureGrid:
    """Patch descriptors of one image.

    ``features`` is float32 (rows, cols, D), row-major like the image; ``patch_grid`` divides
    the original (un-resized) image into the same rows x cols patches.
    """

    features: np.ndarray
    patch_grid: PatchGrid

    def __post_init__(self) -> None:
        f = self.features
        if f.ndim != 3 or f.shape[:2] != (self.patch_grid.rows, self.patch_grid.cols):
            raise ValueError(
                f"features are {f.shape}, the patch grid has {self.patch_grid.rows} x {self.patch_grid.cols} patches"
            )
        if f.dtype != np.float32:
            raise ValueError(f"features must be float32, got {f.dtype}")

    @property
    def descriptor_dim(self) -> int:
        return int(self.features.shape[2])

    def flat(self) -> np.ndarray:
        """Descriptors as (rows * cols, D), patch ``i * cols + j`` first-to-last."""
        return self.features.reshape(-1, self.features.shape[2])


@runtime_checkable
class Backbone(Protocol):
    """A frozen image encoder: ``backbone(rgb uint8 (H, W, 3)) -> FeatureGrid``."""

    descriptor_dim: int
    grid: tuple[int, int]  # (rows, cols)
    input_size: tuple[int, int] | None  # (height, width) the image is resized to

    def __call__(self, rgb: np.ndarray) -> FeatureGrid: ...


def check_rgb(rgb: np.ndarray) -> np.ndarray:
    """Validate an RGB image (uint8, (H, W, 3)) and return it C-contiguous."""
    a = np.asarray(rgb)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"expected an RGB image of shape (H, W, 3), got {a.shape}")
    if a.dtype != np.uint8:
        raise ValueError(f"expected a uint8 RGB image, got dtype {a.dtype}")
    return np.ascontiguousarray(a)


# ---------------------------------------------------------------------------- texture


@dataclass(frozen=True)
class TextureBackboneConfig:
    """Settings of :class:`TextureBackbone` (defaults: 288 x 288 in, 36 x 36 x 384 out)."""

    input_size: tuple[int, int] = (288, 288)  # (height, width); images are resized to it
    grid: tuple[int, int] = (36, 36)  # (rows, cols)
    #: neighbourhood sizes, in patches, at which every per-patch statistic is pooled
    scales: tuple[int, ...] = (1, 3, 5, 7)
    #: LBP counts a neighbour as brighter when it exceeds the centre by this (grey levels)
    lbp_threshold: float = 2.0

    def __post_init__(self) -> None:
        h, w = self.input_size
        r, c = self.grid
        if r <= 0 or c <= 0 or h % (4 * r) or w % (4 * c):
            raise ValueError(
                f"TextureBackboneConfig.input_size {self.input_size} must be positive "
                f"multiples of 4 x grid {self.grid} (patches of a multiple of 4 px)"
            )
        if not self.scales or any(s < 1 or s % 2 == 0 for s in self.scales):
            raise ValueError(f"TextureBackboneConfig.scales must be odd and >= 1, got {self.scales}")

    @property
    def descriptor_dim(self) -> int:
        return _PER_SCALE_DIM * len(self.scales)


_N_OHIST = 8  # unsigned gradient-orientation bins (a power of two)
_N_LBP = 10  # rotation-invariant uniform LBP codes (0..8 ones, plus "non-uniform")
_L_BINS = np.array([15.0, 40.0, 65.0, 90.0])  # soft bin centres of L* (0..100)
_AB_BINS = np.array([-30.0, -10.0, 10.0, 30.0])  # soft bin centres of a* and b*
# colour 9 means + 9 stds; per pyramid level (3) 4 first- + 4 second-order energies,
# |gradient| and |Laplacian|; orientation histograms at 2 levels; LBP at 2 levels; 12 colour bins
_PER_SCALE_DIM = 18 + 3 * 10 + 2 * _N_OHIST + 2 * _N_LBP + 12
#: the factors that bring L*a*b* and HSV to about 0..1
_LAB_SCALE = np.array([0.01, 0.02, 0.02], np.float32)
_HSV_SCALE = np.array([1.0 / 360.0, 1.0, 1.0], np.float32)
#: the soft bins' centres per L*, a*, b* channel and their float32 inverse widths, for the kernel
_SOFT_CENTRES = np.stack([_L_BINS, _AB_BINS, _AB_BINS])
_SOFT_INV_WIDTH = np.array([np.float32(1.0 / (c[1] - c[0])) for c in _SOFT_CENTRES], np.float64)


def _lbp_table() -> np.ndarray:
    """Map each 8-bit LBP code to its rotation-invariant uniform label (0..9)."""
    codes = np.arange(256)
    bits = (codes[:, None] >> np.arange(8)) & 1
    transitions = np.sum(bits != np.roll(bits, 1, axis=1), axis=1)
    return np.where(transitions <= 2, bits.sum(axis=1), 9).astype(np.int64)


_LBP_LABEL = _lbp_table()


class TextureBackbone:
    """Weight-free, deterministic texture and colour descriptors per image patch.

    Per-pixel quantities (colour channels and their squares, oriented-derivative energies at
    three pyramid levels, soft histogram memberships) are averaged over each patch with an
    exact area pooling; neighbourhood statistics are box means of those patch moments, so a
    neighbourhood standard deviation includes the variation between its patches. Borders
    reflect. Features are scaled to roughly unit range by fixed constants (no fitting).

    Layout of a descriptor: one block of 96 per scale in ``config.scales`` (patch only, then
    3 x 3, 5 x 5, 7 x 7 patches); inside a block: means (9) and standard deviations (9) of
    RGB, L*a*b* and HSV; for pyramid levels 1, 1/2, 1/4 of the grey image, mean |first
    derivative| at 0/90/45/135 degrees (4), mean |second derivative| along the same (4), mean
    |gradient| and mean |Laplacian| (10 per level, after a sigma-1 Gaussian); at levels 1 and
    1/2 an 8-bin magnitude-weighted unsigned orientation histogram and a 10-bin rotation-
    invariant uniform LBP histogram; last 4 soft bins each of L*, a* and b* (12).
    """

    def __init__(self, config: TextureBackboneConfig = TextureBackboneConfig(), compiled: bool = True) -> None:
        self.config = config
        #: the per-pixel steps as numba kernels (:mod:`traversability.perception.texture_kernels`,
        #: equal bit for bit); False runs the numpy expressions, the reference
        self.compiled = bool(compiled)
        self.descriptor_dim: int = config.descriptor_dim
        self.grid: tuple[int, int] = tuple(config.grid)  # type: ignore[assignment]
        self.input_size: tuple[int, int] | None = tuple(config.input_size)  # type: ignore[assignment]
        self._pid_cache: dict[tuple[int, int], np.ndarray] = {}

    def __call__(self, rgb: np.ndarray) -> FeatureGrid:
        img = check_rgb(rgb)
        H, W = img.shape[:2]
        h, w = self.config.input_size
        if (H, W) != (h, w):
            img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
        moments = self._patch_moments(img)
        pooled = np.stack([self._neighbourhood(moments, s) for s in self.config.scales])  # (S, r, c, M)
        if self.compiled:
            out = self._features_compiled(pooled)
        else:
            feats = self._features(pooled)  # (S, r, c, 96)
            out = feats.transpose(1, 2, 0, 3).reshape(self.grid[0], self.grid[1], -1)
        return FeatureGrid(features=np.ascontiguousarray(out), patch_grid=PatchGrid(H, W, self.grid[0], self.grid[1]))

    # -------------------------------------------------------------- per-patch moments
    def _pool(self, x: np.ndarray) -> np.ndarray:
        """Area mean of an (h, w) or (h, w, <=4) float32 map over each patch -> (rows, cols, C)."""
        r, c = self.grid
        out = cv2.resize(x, (c, r), interpolation=cv2.INTER_AREA)
        return out.reshape(r, c, -1)

    def _patch_index(self, h: int, w: int) -> np.ndarray:
        """Row-major patch number of every pixel of an (h, w) level, cached per shape."""
        key = (h, w)
        if key not in self._pid_cache:
            r, c = self.grid
            pid = (np.arange(h)[:, None] // (h // r)) * c + (np.arange(w)[None, :] // (w // c))
            self._pid_cache[key] = pid.reshape(-1).astype(np.int64)
        return self._pid_cache[key]

    def _hist(self, bins: np.ndarray, weights: np.ndarray | None, nbins: int) -> np.ndarray:
        """Per-patch means of ``weights`` (None: ones) binned by integer ``bins`` (h, w) -> (rows, cols, nbins)."""
        r, c = self.grid
        h, w = bins.shape
        idx = self._patch_index(h, w) * nbins + bins.reshape(-1)
        wts = None if weights is None else weights.reshape(-1)
        s = np.bincount(idx, weights=wts, minlength=r * c * nbins)
        return (s * (r * c / (h * w))).reshape(r, c, nbins)

    def _patch_moments(self, img: np.ndarray) -> np.ndarray:
        """Every per-patch mean the descriptor is built from, (rows, cols, M)."""
        rgbf = img.astype(np.float32) * np.float32(1.0 / 255.0)
        lab = cv2.cvtColor(rgbf, cv2.COLOR_RGB2Lab)  # L 0..100, a/b about -100..100
        hsv = cv2.cvtColor(rgbf, cv2.COLOR_RGB2HSV)  # H degrees (wraps at red), S, V
        if self.compiled:  # numpy's broadcast over 3 channels is slow; the same products
            from traversability.perception.texture_kernels import scale_channels

            labn, hsvn = scale_channels(lab, _LAB_SCALE), scale_channels(hsv, _HSV_SCALE)
        else:
            labn, hsvn = lab * _LAB_SCALE, hsv * _HSV_SCALE
        parts = [
            self._pool(rgbf),
            self._pool(labn),
            self._pool(hsvn),  # 9 means
            self._pool(rgbf * rgbf),
            self._pool(labn * labn),
            self._pool(hsvn * hsvn),
        ]  # 9 squares
        grey = np.ascontiguousarray(lab[:, :, 0]) * np.float32(2.55)  # 0..255
        levels = [grey, cv2.pyrDown(grey)]
        levels.append(cv2.pyrDown(levels[1]))
        hists = []
        for k, level in enumerate(levels):
            maps, gx, gy = self._derivative_maps(level, self.compiled)
            parts.extend(self._pool(m) for m in maps)
            if k < 2:  # gradient-orientation and LBP histograms at the two finer levels
                hists.append(self._orientation_hist(gx, gy, maps[8]))
                hists.append(self._lbp_hist(level))
        parts.extend(hists)
        # soft colour histograms at half resolution (means are unaffected, it is 4x cheaper)
        half = cv2.resize(lab, (lab.shape[1] // 2, lab.shape[0] // 2), interpolation=cv2.INTER_AREA)
        parts.extend(self._pool(m) for m in self._soft_bins(half, self.compiled))
        return np.concatenate(parts, axis=2).astype(np.float32, copy=False)

    @staticmethod
    def _derivative_maps(level: np.ndarray, compiled: bool = False) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
        """Oriented first- and second-derivative energies, |grad| and |Laplacian| (10 maps), gx, gy."""
        g = cv2.GaussianBlur(level, (5, 5), 1.0)
        gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
        gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
        gxx = cv2.Sobel(g, cv2.CV_32F, 2, 0, ksize=3, scale=0.25)
        gyy = cv2.Sobel(g, cv2.CV_32F, 0, 2, ksize=3, scale=0.25)
        gxy = cv2.Sobel(g, cv2.CV_32F, 1, 1, ksize=3, scale=0.25)
        if compiled:
            from traversability.perception.texture_kernels import derivative_energies

            out = np.empty((10,) + gx.shape, np.float32)
            derivative_energies(gx, gy, gxx, gyy, gxy, out)
            return list(out), gx, gy
        r = np.float32(np.sqrt(0.5))
        maps = [np.abs(gx), np.abs(gy), np.abs((gx + gy) * r), np.abs((gy - gx) * r)]
        # second derivative along t: c^2 gxx + 2 c s gxy + s^2 gyy at 0, 90, 45, 135 degrees
        lap = gxx + gyy
        mid = lap * np.float32(0.5)
        maps += [np.abs(gxx), np.abs(gyy), np.abs(mid + gxy), np.abs(mid - gxy)]
        maps.append(np.sqrt(gx * gx + gy * gy))
        maps.append(np.abs(lap))
        return maps, gx, gy

    def _orientation_hist(self, gx: np.ndarray, gy: np.ndarray, mag: np.ndarray) -> np.ndarray:
        """Magnitude-weighted, linearly interpolated unsigned orientation histogram per patch."""
        ang = cv2.phase(gx, gy)  # [0, 2 pi)
        scale = np.float32(_N_OHIST / np.pi)  # [0, 2 n): unsigned after & (n - 1)
        if self.compiled:
            from traversability.perception.texture_kernels import orientation_patch_sums

            r, c = self.grid
            lo_sums, hi_sums = orientation_patch_sums(ang, mag, scale, r, c, _N_OHIST)
            k = r * c / mag.size  # _hist's scale, each histogram scaled as there, then added
            return (lo_sums * k + hi_sums * k).reshape(r, c, _N_OHIST)
        ang *= scale
        lo = ang.astype(np.int32)
        w_hi = (ang - lo) * mag
        lo &= _N_OHIST - 1
        hi = (lo + 1) & (_N_OHIST - 1)
        return self._hist(lo, mag - w_hi, _N_OHIST) + self._hist(hi, w_hi, _N_OHIST)

    def _lbp_hist(self, level: np.ndarray) -> np.ndarray:
        """Per-patch fractions of the LBP labels of :meth:`_lbp`, (rows, cols, 10)."""
        if not self.compiled:
            return self._hist(self._lbp(level), None, _N_LBP)
        from traversability.perception.texture_kernels import lbp_patch_counts

        r, c = self.grid
        counts = lbp_patch_counts(level, np.float32(self.config.lbp_threshold), r, c, _LBP_LABEL)
        return (counts * (r * c / level.size)).reshape(r, c, _N_LBP)

    def _lbp(self, level: np.ndarray) -> np.ndarray:
        """Rotation-invariant uniform LBP labels (8 neighbours, radius 1, edge-replicated)."""
        p = cv2.copyMakeBorder(level, 1, 1, 1, 1, cv2.BORDER_REPLICATE)
        h, w = level.shape
        centre = level + np.float32(self.config.lbp_threshold)
        code = np.zeros((h, w), np.uint8)
        offsets = ((0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0))
        for bit, (dy, dx) in enumerate(offsets):
            code |= (p[dy : dy + h, dx : dx + w] > centre).astype(np.uint8) << np.uint8(bit)
        return _LBP_LABEL[code]

    @staticmethod
    def _soft_bins(lab: np.ndarray, compiled: bool = False) -> list[np.ndarray]:
        """Triangular memberships of L*, a*, b* in 4 bins each (12 maps; each channel's sum to 1)."""
        if compiled:
            from traversability.perception.texture_kernels import soft_bin_maps

            out = np.empty((12,) + lab.shape[:2])
            soft_bin_maps(np.ascontiguousarray(lab), _SOFT_CENTRES, _SOFT_INV_WIDTH, out)
            return list(out)
        maps = []
        for ch, centres in ((0, _L_BINS), (1, _AB_BINS), (2, _AB_BINS)):
            inv_width = np.float32(1.0 / (centres[1] - centres[0]))
            x = np.clip(lab[:, :, ch], centres[0], centres[-1])
            for cc in centres:
                maps.append(np.maximum(np.float32(1.0) - np.abs(x - np.float32(cc)) * inv_width, np.float32(0.0)))
        return maps

    # -------------------------------------------------------------- scales and features
    @staticmethod
    def _neighbourhood(m: np.ndarray, size: int) -> np.ndarray:
        """Box mean of patch moments over size x size patches (reflected borders)."""
        if size == 1:
            return m
        out = cv2.blur(m, (size, size), borderType=cv2.BORDER_REFLECT)
        return out.reshape(m.shape)

    def _features_compiled(self, m: np.ndarray) -> np.ndarray:
        """:meth:`_features` of every scale in one kernel, laid out as the backbone returns them (rows, cols, S * 96)."""
        from traversability.perception.texture_kernels import texture_descriptors

        o1, o2 = 48, 48 + _N_OHIST + _N_LBP  # the two orientation histograms' first moments
        # their sums as the reference takes them: numpy's sum over the last axis of the same views
        totals = np.stack([m[..., o1 : o1 + _N_OHIST].sum(axis=-1), m[..., o2 : o2 + _N_OHIST].sum(axis=-1)], axis=-1)
        out = np.empty((m.shape[1], m.shape[2], m.shape[0] * _PER_SCALE_DIM), np.float32)
        texture_descriptors(m, totals, out)
        return out

    @staticmethod
    def _features(m: np.ndarray) -> np.ndarray:
        """Turn pooled moments (..., M) into scaled descriptors (..., 96)."""
        i = 0

        def take(n: int) -> np.ndarray:
            nonlocal i
            out = m[..., i : i + n]
            i += n
            return out

        mean, sq = take(9), take(9)
        std = np.sqrt(np.maximum(sq - mean * mean, 0.0))
        out = [(mean - 0.5) * 2.0, std * 5.0]
        for _ in range(3):
            d = take(10)
            out.append(np.sqrt(d / 8.0) - 0.5)  # compress the heavy-tailed energies
        for _ in range(2):
            oh = take(_N_OHIST)
            total = oh.sum(axis=-1, keepdims=True)
            out.append(oh / (total + 1.0) * 4.0 - 0.5)  # orientation distribution
            out.append(take(_N_LBP) * 3.0 - 0.3)  # LBP code fractions
        out.append(take(12) * 2.0 - 0.5)  # colour-bin fractions
        assert i == m.shape[-1]
        return np.concatenate(out, axis=-1)
