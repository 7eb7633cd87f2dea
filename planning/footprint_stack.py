"""The footprint lethal stack, carried from one costmap to the next (issue 22).

For heading bin ``b`` and cell ``c`` of the padded grid the stack says whether the robot's
footprint at ``c`` over bin ``b`` touches a lethal cell or leaves the map
(:meth:`planning.costmap.Costmap.footprint_lethal_stack`). The learned trials build a costmap
per replan, and from one replan to the next only a few cells turn lethal or free (about 1-80
of ~1000 on paper_sim), yet rebuilding the stack cost 10-25 ms, twice per replan (the
relocation check and the planner use two paddings).

:class:`FootprintCoverage` keeps, for one geometry (map shape, padding, footprint offsets),
the *coverage counts* of the latest lethal mask: how many lethal cells the footprint at
``(b, c)`` covers. A new mask updates the counts by the cells that changed (each one adds or
removes 1 at every ``(b, l - k)``, ``k`` an offset of bin ``b``), so it costs the changed
cells times the footprint's cells and bins. The stack is ``counts > 0`` or "the footprint's
offset box leaves the map": booleans, equal to a rebuild exactly (``tests/planning/
test_footprint_stack.py`` checks every update against the definition).
"""

from __future__ import annotations

import numpy as np

#: above this many (lethal cell, offset) pairs per bin, full counts come from a correlation
#: with the footprint kernel instead of a scatter (large lethal areas, e.g. walls of a big map)
MAX_SCATTER_PAIRS = 4_000_000


class FootprintCoverage:
    """Coverage counts and footprint lethal stack of the latest lethal mask of one geometry.

    ``shape`` (nx, ny) is the map's, ``pad`` the padding ring (lethal), ``offsets`` per heading
    bin the (dx, dy) cell offsets the footprint can cover (:meth:`Costmap.footprint_offsets`).
    """

    def __init__(self, shape: tuple[int, int], pad: int, offsets: list[tuple[np.ndarray, np.ndarray]]) -> None:
        nx, ny = shape
        self.map_shape = (int(nx), int(ny))
        self.pad = int(pad)
        self.offsets = offsets
        self.shape = (len(offsets), nx + 2 * pad, ny + 2 * pad)  # the stack's
        edge = np.zeros(self.shape, dtype=bool)
        ix = np.arange(nx + 2 * pad) - pad
        iy = np.arange(ny + 2 * pad) - pad
        for b, (dx, dy) in enumerate(offsets):
            # the map is a rectangle, so the footprint leaves it exactly when its offset box does
            edge[b] |= ((ix + dx.min() < 0) | (ix + dx.max() >= nx))[:, None]
            edge[b] |= ((iy + dy.min() < 0) | (iy + dy.max() >= ny))[None, :]
        self._edge = edge.reshape(-1)
        self.lethal: np.ndarray | None = None  # the mask the counts describe (read-only)
        self.stack: np.ndarray | None = None  # its stack (read-only)
        self._counts: np.ndarray | None = None  # flat (bins x padded cells)
        # a count is at most a bin's number of offsets
        self._dtype = np.uint16 if max(len(dx) for dx, _ in offsets) <= np.iinfo(np.uint16).max else np.uint32

    # ------------------------------------------------------------------ counts
    def _pairs(self, lx: np.ndarray, ly: np.ndarray, b: int) -> np.ndarray:
        """Flat padded-cell indices of ``l - k`` for lethal cells ``l`` and bin ``b``'s offsets ``k``,
        inside the padded grid (a footprint centred elsewhere leaves the map: the edge covers it)."""
        _, X, Y = self.shape
        dx, dy = self.offsets[b]
        cx = (lx[:, None] - dx[None, :] + self.pad).reshape(-1)
        cy = (ly[:, None] - dy[None, :] + self.pad).reshape(-1)
        keep = (cx >= 0) & (cy >= 0) & (cx < X) & (cy < Y)
        return cx[keep] * Y + cy[keep]

    def _full_counts(self, lethal: np.ndarray) -> np.ndarray:
        bins, X, Y = self.shape
        counts = np.empty(bins * X * Y, dtype=self._dtype)
        lx, ly = np.nonzero(lethal)
        for b, (dx, _dy) in enumerate(self.offsets):
            part = counts[b * X * Y : (b + 1) * X * Y]
            if len(lx) * len(dx) <= MAX_SCATTER_PAIRS:
                part[:] = np.bincount(self._pairs(lx, ly, b), minlength=X * Y)
            else:
                part[:] = self._correlated(lethal, b).reshape(-1)
        return counts

    def _correlated(self, lethal: np.ndarray, b: int) -> np.ndarray:
        """Bin ``b``'s counts as ``sum_k lethal[c + k]`` over the padded grid (exact integer sums)."""
        from scipy import ndimage

        dx, dy = self.offsets[b]
        reach = int(max(np.abs(dx).max(), np.abs(dy).max()))
        kernel = np.zeros((2 * reach + 1, 2 * reach + 1), dtype=self._dtype)
        kernel[reach + dx, reach + dy] = 1
        big = np.pad(lethal.astype(self._dtype), self.pad + reach)
        out = ndimage.correlate(big, kernel, mode="constant", cval=0)
        return out[reach : reach + self.shape[1], reach : reach + self.shape[2]]

    def _apply(self, cells: np.ndarray, delta: int) -> np.ndarray:
        """Add ``delta`` (+1 / -1) to the counts of every pair of ``cells`` (bool mask); return the pairs."""
        bins, X, Y = self.shape
        lx, ly = np.nonzero(cells)
        flat = np.concatenate([self._pairs(lx, ly, b) + b * X * Y for b in range(bins)])
        (np.add if delta > 0 else np.subtract).at(self._counts, flat, self._dtype(1))
        return flat

    # ------------------------------------------------------------------ stack
    def stack_for(self, lethal: np.ndarray) -> np.ndarray:
        """The read-only ``(bins, nx + 2 pad, ny + 2 pad)`` stack of ``lethal`` (an (nx, ny) bool mask).

        The same mask as the latest one returns the same array; another one updates the
        counts by the changed cells (or recounts, when most cells changed)."""
        if lethal.shape != self.map_shape:
            raise ValueError(f"FootprintCoverage: lethal mask {lethal.shape} is not the map's {self.map_shape}")
        if self.lethal is not None and np.array_equal(lethal, self.lethal):
            return self.stack
        added = removed = None
        if self.lethal is not None:
            added, removed = lethal & ~self.lethal, self.lethal & ~lethal
            # updating costs the changed cells, recounting the lethal ones (speed only: both are exact)
            if 4 * (np.count_nonzero(added) + np.count_nonzero(removed)) > np.count_nonzero(lethal):
                added = removed = None
        if added is None:
            self._counts = self._full_counts(lethal)
            flat = (self._counts > 0) | self._edge
        else:
            flat = self.stack.reshape(-1).copy()
            raised = self._apply(added, +1)
            lowered = self._apply(removed, -1)
            flat[raised] = True
            flat[lowered] = (self._counts[lowered] > 0) | self._edge[lowered]
        out = flat.reshape(self.shape)
        out.setflags(write=False)
        self.lethal, self.stack = lethal, out
        return out
