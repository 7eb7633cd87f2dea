"""Where Nav2's sample lattice primitive files live: vendored under tests/data/nav2_lattice/
(Apache-2.0, see the NOTICE there), so a clone of the repository alone runs every Nav2 test."""

from __future__ import annotations

from pathlib import Path

NAV2_DIR = Path(__file__).resolve().parents[1] / "data" / "nav2_lattice"
NAV2_FILES = {"ackermann": "10cm_0.5m_ackermann.json", "diff": "5cm_0.5m_diff.json", "omni": "5cm_0.5m_omni.json"}


def nav2_path(model: str) -> Path:
    """Path of the vendored Nav2 sample file for ``model``."""
    return NAV2_DIR / NAV2_FILES[model]
