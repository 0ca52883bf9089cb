"""The simulator's run of the same case, the real-time loop's reference: with the case's input
delay increased by the injected network delay when that is m whole loop steps."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ScenarioError

__all__ = ["case_name", "simulated_case"]


def simulated_case(config: Any, case: str | None, overrides: Sequence[str] = (), *,
                   extra_delay: float = 0.0) -> dict[str, np.ndarray]:
    """The simulator's ``t``, ``y`` and ``u`` of ``case`` (:func:`delaycomp.runner.simulate_case`,
    the one case, no loop analysis).

    Parameters
    ----------
    config : path, YAML text or mapping
        The scenario.
    case : str or None
        The case (None: the only one).
    overrides : sequence of str
        ``--set`` overrides, as the real-time processes got them.
    extra_delay : float
        Added to the case's constant input delay τ_i, s (the injected network delay, m·dt).

    Raises
    ------
    ScenarioError
        Unknown case; an ``extra_delay`` on a case whose input delay is not constant.
    """
    from .. import blocks  # noqa: F401  (registers the built-in blocks)
    from ..runner import simulate_case
    from ..scenario import load_scenario

    scenario = load_scenario(config, overrides=overrides)
    name = case_name(scenario, case)
    extra = [f"cases.{name}.analysis.margins=false"]
    if extra_delay:
        tau = scenario.cases[name].delay.constant_tau()
        if tau is None:
            raise ScenarioError("the simulator equivalence of an injected network delay needs a "
                                "constant input delay, found "
                                f"{type(scenario.cases[name].delay).__name__}",
                                key=f"cases.{name}.delay")
        extra.append(f"cases.{name}.delay.tau={float(tau) + float(extra_delay)!r}")
    scenario = load_scenario(config, overrides=[*overrides, *extra])
    res = simulate_case(scenario.cases[name])
    return {"t": np.asarray(res.t), "y": np.asarray(res.signals["y"]),
            "u": np.asarray(res.signals["u"])}


def case_name(scenario: Any, case: str | None) -> str:
    """``case``, checked against the scenario's cases (None: the only one); a
    :class:`ScenarioError` naming the cases otherwise."""
    if case is None:
        if len(scenario.cases) != 1:
            raise ScenarioError(f"--case: the scenario has {len(scenario.cases)} cases "
                                f"({', '.join(scenario.cases)}); name one")
        return next(iter(scenario.cases))
    if case not in scenario.cases:
        raise ScenarioError(f"--case: no case {case!r}, expected one of "
                            f"{', '.join(scenario.cases)}")
    return case
