"""Shared fixtures for the planning tests."""

from __future__ import annotations

import pytest

from tests.planning.nav2_files import nav2_path


@pytest.fixture
def nav2_file():
    """``nav2_file(model)`` -> path of Nav2's vendored sample primitive file."""
    return nav2_path
