"""What each process of the loop records, and its ``.npz`` file (written atomically)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_files import atomic_path

__all__ = ["ControllerRecord", "PlantRecord"]


def _save(record: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f.name: getattr(record, f.name) for f in fields(record)
              if isinstance(getattr(record, f.name), np.ndarray)}
    meta = {f.name: getattr(record, f.name) for f in fields(record) if f.name not in arrays}
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, meta=np.asarray(json.dumps(meta)), **arrays)
    return path


def _load(cls: type, path: str | Path) -> Any:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        arrays = {name: data[name] for name in data.files if name != "meta"}
    return cls(**meta, **arrays)


@dataclass
class PlantRecord:
    """The plant process's record of a run (times in s from tick 0 of the monotonic clock).

    Attributes
    ----------
    k : ndarray of int
        Steps run.
    scheduled, actual : ndarray
        When each tick was due and when it started, s.
    y : ndarray
        y_meas(k), sent to the controller.
    u : ndarray
        The u applied at step k.
    u_index : ndarray of int
        Which step's u(j) that was (``k`` when on time; −1 the initial hold, 0).
    u_release : ndarray
        When that u(j) was received (released by the delay line), s (NaN for the initial hold).
    counts : dict
        Datagrams: ``received``, ``late`` (after their own step's application deadline),
        ``out_of_order`` (older than a u already received: dropped), ``duplicates``,
        ``undelivered`` (u(j) never received by the end), ``rejected``, ``foreign``.
    """

    period: float
    dt: float
    steps: int
    deadline: float
    network_delay: str
    session: int
    started_at: str
    k: np.ndarray
    scheduled: np.ndarray
    actual: np.ndarray
    y: np.ndarray
    u: np.ndarray
    u_index: np.ndarray
    u_release: np.ndarray
    counts: dict[str, int] = field(default_factory=dict)
    error: str | None = None

    @property
    def misses(self) -> np.ndarray:
        """Steps whose own u(k) was not applied (the held u was), bool."""
        return self.u_index != self.k

    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz) atomically; returns it."""
        return _save(self, path)

    @classmethod
    def load(cls, path: str | Path) -> PlantRecord:
        return _load(cls, path)


@dataclass
class ControllerRecord:
    """The controller process's record: one row per controller step.

    Attributes
    ----------
    k : ndarray of int
        Controller steps run.
    r, y : ndarray
        The reference and the measurement the step used.
    y_index : ndarray of int
        Which y(j) that was (``k``; ``j < k`` when y(k) was lost and the last y held).
    u : ndarray
        u(k) it computed.
    compute : ndarray
        Wall time of ``reference()`` + ``step()``, s.
    sent : ndarray
        Whether u(k) was sent (a step run to catch up over a lost y is not).
    counts : dict
        Datagrams: ``received``, ``out_of_order`` (older than a step already run: dropped),
        ``rejected``, ``foreign``.
    """

    period: float
    dt: float
    steps: int
    network_delay: str
    session: int
    k: np.ndarray
    r: np.ndarray
    y: np.ndarray
    y_index: np.ndarray
    u: np.ndarray
    compute: np.ndarray
    sent: np.ndarray
    counts: dict[str, int] = field(default_factory=dict)
    error: str | None = None

    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz) atomically; returns it."""
        return _save(self, path)

    @classmethod
    def load(cls, path: str | Path) -> ControllerRecord:
        return _load(cls, path)
