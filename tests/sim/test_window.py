"""The kernel's window: steps ``k0 .. k1-1`` per call, state carried in the arrays, so a run cut
into windows is the run in one call (bit for bit)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from delaycomp.api import load_scenario
from delaycomp.loop import build_case
from delaycomp.sim import KERNEL_STATE, allocate_state, compile_diagram, run_compiled
from delaycomp.sim.kernel import RLS_N, RLS_W, STATUS_OK, STEP_FULL, STEP_OUTPUTS, step_loop

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize(("config", "case", "t_end"), [
    ("fig7_6", "dob_adaptive_sp", 15.0),    # LTI, delays, an algebraic loop, RLS
    ("online_nmp_dob", "online", 2.0),      # a scheduled plant, a model selection, RLS
    ("fig6_11", "oracle_sp", 15.0),          # time-varying delay schedules
])
def test_windows_compose_into_the_whole_run(config, case, t_end, cache_dir):
    over = [f"time.t_end={t_end}"]
    if case == "online":  # a coarser grid of re-designs: 29 models, not 415
        over.append("cases.online.compensators.0.grid_ratio=1.08")
    scenario = load_scenario(CONFIGS / f"{config}.yaml", overrides=over)
    compiled = compile_diagram(build_case(scenario.cases[case], cache_dir=str(cache_dir)).diagram)
    whole = run_compiled(compiled)
    assert whole.status == "ok"
    state = allocate_state(compiled)
    n = compiled.n_steps
    cuts = [0, 1, 2, 7, n // 3, n // 3 + 1, n - 5, n]
    outs = []
    for k0, k1 in itertools.pairwise(cuts):
        args = dict(state, exo=np.ascontiguousarray(compiled.exo[k0:k1]),
                    out=np.zeros((compiled.record_idx.size, k1 - k0)))
        if k1 - k0 == 1 and not compiled.rls.tab.shape[0]:
            # the output phase alone first: without an estimator (whose output phase pushes
            # its delay lines) it changes nothing the step reads
            status, k, _ = step_loop(k0, k1, STEP_OUTPUTS, *(args[a] for a in KERNEL_STATE))
            assert (status, k) == (STATUS_OK, k0)
        status, k, _ = step_loop(k0, k1, STEP_FULL, *(args[a] for a in KERNEL_STATE))
        assert (status, k) == (STATUS_OK, k1)
        outs.append(args["out"])
    out = np.hstack(outs)
    for i, trace in enumerate(compiled.record):
        np.testing.assert_array_equal(out[i], whole.signals[trace], err_msg=trace)
    for j, name in enumerate(compiled.rls.names):
        wo, m = int(compiled.rls.tab[j, RLS_W]), int(compiled.rls.tab[j, RLS_N])
        np.testing.assert_array_equal(state["rls_theta"][wo:wo + m],
                                      whole.estimates[name]["theta_final"])
