"""Fixtures the whole suite shares. The test tree mirrors the package (tests/<stage>/)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory: pytest.TempPathFactory):
    """A design cache of this test module's own: H∞ and MP designs run cold, once per module."""
    return tmp_path_factory.mktemp("design_cache")


@pytest.fixture
def local_cluster():
    """``distributed.LocalCluster`` for tests: no dashboard, and the scheduler's HTTP server on a
    free port — its default, 8787, may be held by another cluster on the machine, and the
    warning distributed then gives is an error in this suite."""
    import functools

    distributed = pytest.importorskip("distributed")
    return functools.partial(distributed.LocalCluster, dashboard_address=None,
                             scheduler_kwargs={"dashboard_address": ":0"})
