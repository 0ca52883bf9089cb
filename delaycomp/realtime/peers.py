"""What the two processes step: any object with the plant's or the controller's step interface
(:mod:`delaycomp.online`'s, or a test's own), and how the command line builds the real ones."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import PurePath
from typing import Any, Protocol

__all__ = ["ControllerLike", "PlantLike", "load_controller", "load_plant"]


class PlantLike(Protocol):
    """The plant side of a loop: ``measure()`` y(k) (no side effect), ``apply(u)`` ends step k,
    ``reset()`` returns to step 0 as built."""

    @property
    def dt(self) -> float:
        """The loop step, s."""

    @property
    def k(self) -> int:
        """The step about to be run."""

    def measure(self) -> float: ...

    def apply(self, u: float) -> None: ...

    def reset(self) -> None: ...


class ControllerLike(Protocol):
    """The controller side: ``reference()`` r(k) (no side effect), ``step(r, y)`` → u(k),
    ``reset()`` returns to step 0 as built."""

    @property
    def dt(self) -> float:
        """The loop step, s."""

    @property
    def k(self) -> int:
        """The step about to be run."""

    def reference(self) -> float: ...

    def step(self, r: float, y: float) -> float: ...

    def reset(self) -> None: ...


def load_plant(config: Any, case: str | None, overrides: Sequence[str] = ()) -> PlantLike:
    """The :class:`delaycomp.online.Plant` of ``case`` of scenario ``config``."""
    from ..online import Plant

    return Plant.from_scenario(_source(config), case=case, overrides=list(overrides))


def load_controller(config: Any, case: str | None,
                    overrides: Sequence[str] = ()) -> ControllerLike:
    """The :class:`delaycomp.online.Controller` of ``case`` of scenario ``config``."""
    from ..online import Controller

    return Controller.from_scenario(_source(config), case=case, overrides=list(overrides))


def _source(config: Any) -> Any:
    """A path as its string (what ``from_scenario`` reads as a file name)."""
    return str(config) if isinstance(config, PurePath) else config
