"""The Smith predictor with an online delay estimate (``delay_estimating_smith``, Fig 3.4).

With the nominal model exact and a constant delay, once the bank has locked on τ the delayed
model branch y_n(t − τ̂) is the measurement itself (y = P u(t − τ) = y_n(t − τ)), so the loop
is the exact SP of eq. 3-2 from then on; the design records the grid; bad settings are refused.
"""

from __future__ import annotations

import numpy as np
import pytest

from delaycomp.api import simulate
from delaycomp.errors import ScenarioError
from delaycomp.scenario import parse_scenario

PLANT = "{type: tf, num: [1.0], den: [1.0, 1.0]}"
CONTROLLER = "{type: tf, num: [2.0, 2.0], den: [1.0, 0.0], discretization: tustin}"


def _scenario(compensator: str, *, tau: float = 1.5, t_end: float = 40.0):
    return parse_scenario(f"""
name: delay_smith_test
time: {{dt: 0.01, t_end: {t_end}}}
plant: {PLANT}
controller: {CONTROLLER}
reference: {{type: square, offset: 0.5, amplitude: 0.5, period: 10.0}}
delay: {{type: constant, tau: {tau}}}
divergence: {{bound: 1.0e3}}
analysis: {{margins: false}}
record: {{signals: [smith/y_hat, smith/tau_hat, smith/tau_confidence, smith/tau_held]}}
cases:
  bank:
    compensators:
      - {compensator}
""")


@pytest.mark.parametrize("tau", [1.5, 1.234])
def test_locked_estimate_is_the_exact_smith_predictor(tau):
    case = simulate(_scenario("{type: delay_estimating_smith, tau_max: 3.0, tau_initial: 1.0}",
                              tau=tau)).cases["bank"]
    assert case.status == "ok"
    s = case.signals
    locked = np.flatnonzero(s["smith/tau_held"] == 0.0)
    assert locked.size
    assert s["smith/tau_held"][0] == 1.0
    assert s["smith/tau_hat"][0] == 1.0  # tau_initial until the first confident estimate
    # within one grid step (dt) from the first confident estimate; to round-off at the end (at
    # dt = 10 ms neighbouring increments are nearly collinear: the two-tap fit sharpens with
    # every edge of the reference, measured 2e-3, 2e-7, 5e-10 s after the first three)
    assert np.max(np.abs(s["smith/tau_hat"][locked[0]:] - tau)) <= 0.01
    after = slice(-1000, None)
    assert np.max(np.abs(s["smith/tau_hat"][after] - tau)) <= 1e-9
    # the delayed model branch cancels the measurement: e = r − y_n, eq. 3-2's loop
    assert np.max(np.abs(s["smith/y_hat"][after] - s["y"][after])) <= 1e-9
    design = case.attrs["design"]["smith"]
    assert (design["kind"], design["n_grid"], design["grid"]) == ("delay_bank", 301, 0.01)


def test_grid_must_be_a_multiple_of_dt():
    with pytest.raises(ScenarioError, match=r"grid 0.015 s is not a whole multiple"):
        simulate(_scenario("{type: delay_estimating_smith, tau_max: 3.0, grid: 0.015}"))


def test_tau_initial_beyond_tau_max_is_refused():
    with pytest.raises(ScenarioError, match=r"tau_initial = 5.0 s exceeds tau_max = 3.0 s"):
        _scenario("{type: delay_estimating_smith, tau_max: 3.0, tau_initial: 5.0}")


@pytest.mark.parametrize("rate", [1e200, 1e-170])
def test_an_excitation_rate_whose_window_energy_over_or_underflows_is_refused(rate):
    # E0 = (rate·dt)²/(1 − λ): inf made Python's ** raise, 0 made the kernel divide 0/0 at rest
    with pytest.raises(ScenarioError, match=r"excitation_rate: expected a value"):
        _scenario(f"{{type: delay_estimating_smith, tau_max: 3.0, excitation_rate: {rate}}}")


def test_the_compiler_refuses_a_window_energy_that_is_not_positive_and_finite():
    from delaycomp.errors import TopologyError
    from delaycomp.loop import build_case
    from delaycomp.sim import compile_diagram

    sc = _scenario("{type: delay_estimating_smith, tau_max: 3.0, excitation_rate: 1e-100, "
                   "forgetting: 0.5}")
    built = build_case(sc.cases["bank"])
    # (1e-100 · 0.01)² / 0.5 = 2e-204: representable, the check passes
    compile_diagram(built.diagram)
    bank = next(e for e in built.diagram.elements if type(e).__name__ == "DelayBankElement")
    object.__setattr__(bank, "excitation_rate", 1e-170)  # below the schema: the compiler's guard
    with pytest.raises(TopologyError, match=r"excitation scale E0 = 0"):
        compile_diagram(built.diagram)
