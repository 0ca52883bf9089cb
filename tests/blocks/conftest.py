"""A block alone: a prepared loop builder (no standard loop around it) as the stub a compensator
builds into, and its elements run on given input signals (bdsim's test-each-block habit)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from delaycomp.loop import Diagram, LoopBuilder
from delaycomp.scenario import parse_scenario
from delaycomp.sim import simulate_diagram


class BlockAlone:
    """One compensator built on a prepared :class:`~delaycomp.loop.LoopBuilder`.

    ``loop`` holds what the block added (``elements``, ``slots``, ``loops``, ``design``);
    :meth:`run` drives those elements alone with the loop signals they read given as inputs.
    """

    def __init__(self, compensator: dict, *, plant: dict, dt: float, t_end: float,
                 delay: float = 0.0, cache_dir=None):
        text = yaml.safe_dump({
            "time": {"dt": dt, "t_end": t_end}, "plant": plant,
            "controller": {"type": "tf", "num": [1.0], "den": [1.0]},
            "delay": {"type": "constant", "tau": delay}, "compensators": [compensator],
            "analysis": {"margins": False}})
        self.case = parse_scenario(text).cases["main"]
        self.loop = LoopBuilder(self.case, cache_dir=cache_dir)
        self.loop.prepare()
        self.block = self.case.compensators[0]
        self.block.build(self.loop)

    @property
    def t(self) -> np.ndarray:
        return self.loop.t

    def run(self, inputs: dict[str, np.ndarray], record: list[str]) -> dict[str, np.ndarray]:
        """The block's elements alone on the loop's grid, with ``inputs`` (signal → samples)
        as exogenous signals; the recorded signals by name."""
        diagram = Diagram(dt=self.loop.dt, n_steps=self.loop.n_steps,
                          exogenous={k: np.asarray(v, float) for k, v in inputs.items()},
                          elements=list(self.loop.elements), record={s: s for s in record},
                          units={s: "" for s in record}, divergence_bound=1e12)
        result = simulate_diagram(diagram)
        assert result.status == "ok"
        return result.signals


@pytest.fixture
def block_alone():
    """``block_alone(compensator, plant=..., dt=..., t_end=..., delay=...)`` → BlockAlone."""
    return BlockAlone
