"""Where Nav2's sample lattice primitive files live (read in place, never copied into the package)."""

from __future__ import annotations

from pathlib import Path

import pytest

NAV2_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "reference" / "nav2_lattice"
NAV2_FILES = {"ackermann": "10cm_0.5m_ackermann.json", "diff": "5cm_0.5m_diff.json", "omni": "5cm_0.5m_omni.json"}


def nav2_path(model: str) -> Path:
    """Path of the Nav2 sample file for ``model``; skips the test when the reference folder is absent."""
    path = NAV2_DIR / NAV2_FILES[model]
    if not path.is_file():
        pytest.skip(f"Nav2 lattice sample {path} is not available (needs ../shared/reference/nav2_lattice "
                    "beside the repository)")
    return path
