"""What the two processes step: any object with the plant's or the controller's step interface
(:mod:`delaycomp.online`'s, or a test's own), and how the command line builds the real ones."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator, Sequence
from pathlib import PurePath
from typing import Any, Protocol, runtime_checkable

__all__ = ["ControllerLike", "PlantLike", "load_controller", "load_plant", "warm_up"]


@runtime_checkable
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


@runtime_checkable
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


@contextlib.contextmanager
def _ctrl_c_deferred() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) until the block ends, then raise it: one arriving while numba
    compiles or loads a kernel lands in an llvmlite callback, which swallows it and may leave
    the process to crash at exit."""
    if threading.current_thread() is not threading.main_thread() or \
            not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)  # a pending Ctrl-C is raised now


def warm_up(obj: PlantLike | ControllerLike) -> None:
    """Run ``obj`` one step and reset it, before a loop's clock starts: the first step of a
    :mod:`delaycomp.online` object compiles (or loads) its kernel, seconds that tick 0 cannot
    wait. ``reset()`` restores the state as built, bit for bit."""
    with _ctrl_c_deferred():
        if isinstance(obj, PlantLike):
            obj.measure()
            obj.apply(0.0)
        else:
            obj.step(obj.reference(), 0.0)
        obj.reset()
