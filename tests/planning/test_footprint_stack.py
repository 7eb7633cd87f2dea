"""The footprint lethal stack, updated from costmap to costmap, equals its definition (issue 22).

The definition, written out here on shifted masks: the footprint at padded cell ``c`` over bin
``b`` is lethal when its offset box leaves the map or a cell ``c + k`` (``k`` one of bin ``b``'s
offsets) is lethal. Every update of :class:`FootprintCoverage` (cells turning lethal, turning
free, both, most of the map, none) is compared with it, as is every route a count can take
(scatter, correlation, the two dtypes).
"""

from __future__ import annotations

import numpy as np
import pytest

from planning import costmap as costmap_module
from planning import footprint_stack
from planning.costmap import Costmap, CostmapConfig
from planning.footprint_stack import FootprintCoverage


def reference_stack(cm: Costmap, pad: int) -> np.ndarray:
    """The footprint lethal stack of ``cm`` by its definition (module docstring)."""
    nx, ny = cm.shape
    bins = cm.config.footprint_bins
    out = np.zeros((bins, nx + 2 * pad, ny + 2 * pad), dtype=bool)
    ix, iy = np.arange(nx + 2 * pad) - pad, np.arange(ny + 2 * pad) - pad
    for b in range(bins):
        dx, dy = cm.footprint_offsets(b)
        r = int(max(np.abs(dx).max(), np.abs(dy).max()))
        big = np.pad(cm.lethal, pad + r)  # False off the map
        for kx, ky in zip(dx.tolist(), dy.tolist()):
            out[b] |= big[r + kx : r + kx + nx + 2 * pad, r + ky : r + ky + ny + 2 * pad]
        out[b] |= ((ix + dx.min() < 0) | (ix + dx.max() >= nx))[:, None]
        out[b] |= ((iy + dy.min() < 0) | (iy + dy.max() >= ny))[None, :]
    return out


def _costmap(lethal: np.ndarray, config: CostmapConfig) -> Costmap:
    return Costmap(np.full(lethal.shape, 0.3), lethal, (0.0, 0.0), 0.1, config)


CONFIGS = [
    CostmapConfig(footprint_length_m=0.5, footprint_width_m=0.3, footprint_bins=8),
    CostmapConfig(footprint_bins=16, footprint_padding_m=0.05),
    CostmapConfig(use_footprint=False, footprint_bins=4),
]


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("pad", [0, 3])
def test_every_update_of_a_replan_sequence_equals_the_definition(config, pad, monkeypatch):
    costmap_module._COVERAGE.clear()
    recounts = []
    full = FootprintCoverage._full_counts
    monkeypatch.setattr(FootprintCoverage, "_full_counts", lambda self, m: recounts.append(1) or full(self, m))
    rng = np.random.default_rng(pad)
    lethal = rng.uniform(size=(40, 30)) < 0.08
    for step in range(12):
        cm = _costmap(lethal, config)
        stack = cm.footprint_lethal_stack(pad)
        assert not stack.flags.writeable
        np.testing.assert_array_equal(stack, reference_stack(cm, pad), err_msg=f"step {step}")
        # the next replan: a few cells turn lethal or free; every fourth step most of the map changes
        flips = rng.uniform(size=lethal.shape) < (0.5 if step % 4 == 3 else 0.01)
        if step == 5:
            flips[:] = False  # the same lethal cells: the stack is shared
            nxt = _costmap(lethal ^ flips, config)
            assert nxt.footprint_lethal_stack(pad) is stack
        lethal = lethal ^ flips
    assert 2 <= len(recounts) <= 5  # the first mask and the large changes; the others were updates


def test_cells_on_the_border_and_an_empty_mask():
    costmap_module._COVERAGE.clear()
    config = CONFIGS[0]
    lethal = np.zeros((25, 20), dtype=bool)
    for mask in (lethal, _edges(lethal), lethal, np.ones_like(lethal), _edges(lethal)):
        cm = _costmap(mask, config)
        np.testing.assert_array_equal(cm.footprint_lethal_stack(2), reference_stack(cm, 2))


def _edges(mask: np.ndarray) -> np.ndarray:
    out = np.zeros_like(mask)
    out[0, :] = out[-1, :] = out[:, 0] = out[:, -1] = True
    out[10, 7] = True
    return out


def test_the_correlation_route_counts_as_the_scatter(monkeypatch):
    """Large lethal areas are counted by correlating with the footprint kernel: same counts."""
    config = CONFIGS[1]
    rng = np.random.default_rng(7)
    lethal = rng.uniform(size=(35, 28)) < 0.2
    offsets = [_costmap(lethal, config).footprint_offsets(b) for b in range(config.footprint_bins)]
    scattered = FootprintCoverage(lethal.shape, 4, offsets)
    scattered.stack_for(lethal)
    monkeypatch.setattr(footprint_stack, "MAX_SCATTER_PAIRS", 0)
    correlated = FootprintCoverage(lethal.shape, 4, offsets)
    correlated.stack_for(lethal)
    np.testing.assert_array_equal(correlated._counts, scattered._counts)
    # and an update by changed cells after a correlated count
    flips = rng.uniform(size=lethal.shape) < 0.01
    np.testing.assert_array_equal(correlated.stack_for(lethal ^ flips), scattered.stack_for(lethal ^ flips))


def test_counts_switch_to_32_bits_for_a_footprint_of_more_than_65535_cells():
    big = [(np.arange(70_000) % 3 - 1, np.zeros(70_000, dtype=np.int64))]
    assert FootprintCoverage((5, 5), 0, big)._dtype == np.uint32
    assert FootprintCoverage((5, 5), 0, [(np.zeros(1, np.int64), np.zeros(1, np.int64))])._dtype == np.uint16


def test_a_mask_of_another_shape_is_refused():
    cov = FootprintCoverage((5, 4), 0, [(np.zeros(1, np.int64), np.zeros(1, np.int64))])
    with pytest.raises(ValueError, match="not the map's"):
        cov.stack_for(np.zeros((4, 5), dtype=bool))
