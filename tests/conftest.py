"""Fixtures the whole suite shares. The test tree mirrors the package (tests/<stage>/)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory: pytest.TempPathFactory):
    """A design cache of this test module's own: H∞ and MP designs run cold, once per module."""
    return tmp_path_factory.mktemp("design_cache")
