"""Where design steps (H∞ synthesis, MP approximation) keep their results on disk."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_root"]


def cache_root(cache_dir: str | os.PathLike[str] | bool | None = None) -> Path:
    """The design cache folder: ``cache_dir`` if given, else ``$DELAYCOMP_CACHE``, else
    ``~/.cache/delaycomp`` (``True`` means the default too)."""
    if cache_dir is None or cache_dir is True:
        env = os.environ.get("DELAYCOMP_CACHE")
        cache_dir = env if env else Path.home() / ".cache" / "delaycomp"
    return Path(cache_dir).expanduser()
