"""Diagram builders that go through the user's path: scenario file → validated case → loop.

``python bench/bench_kernel.py --builder scenario_builder:fig6_8`` times the kernel on exactly
what ``delaycomp run configs/fig6_8.yaml`` simulates (its ``tau10`` case), at the issue's 1 ms
step over 200 s, with the divergence bound raised so that all 200 000 steps run.
"""

from __future__ import annotations

from pathlib import Path

from delaycomp.loop import build_case
from delaycomp.scenario import load_scenario

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "fig6_8.yaml"


def fig6_8(case: str = "tau10"):
    scenario = load_scenario(CONFIG, overrides=["time.dt=0.001", "time.t_end=200",
                                                "divergence.bound=1e12"])
    return build_case(scenario.cases[case]).diagram
