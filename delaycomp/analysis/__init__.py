"""Loop analysis: frequency response, Nyquist/Bode data, stability margins, trace metrics.

Pure numpy/scipy/python-control (plus the numba kernels of the batched Monte Carlo paths); it
imports nothing from the simulation or plotting parts of :mod:`delaycomp`.

* :mod:`.frequency` -- L(jω), default grids, Bode and Nyquist data (winding-number count),
  batched Horner evaluation;
* :mod:`.margins` -- gain/phase/delay margins with every crossover, batched margins;
* :mod:`.metrics` -- IAE, ISE, ITAE, overshoot, settling time, ... of one trace;
* :mod:`.open_loop` -- the loop engine the two first share;
* :mod:`.maps` -- the delay × uncertainty map's cells, from a sweep file.

The names below load their module on first use (numba and python-control only when needed).
"""

from __future__ import annotations

import importlib

__all__ = [
    "BodeData",
    "DelaySum",
    "FinitePrefix",
    "Margins",
    "NyquistData",
    "batch_frequency_response",
    "batch_margins",
    "bode_data",
    "default_grid",
    "finite_prefix",
    "frequency_response",
    "iae",
    "ise",
    "itae",
    "loop_margins",
    "nyquist_data",
    "overshoot",
    "rms",
    "settling_time",
    "steady_state_error",
    "step_metrics",
    "undershoot",
]

_WHERE = {
    "BodeData": "frequency",
    "DelaySum": "open_loop",
    "FinitePrefix": "metrics",
    "Margins": "margins",
    "NyquistData": "frequency",
    "batch_frequency_response": "frequency",
    "batch_margins": "margins",
    "bode_data": "frequency",
    "default_grid": "frequency",
    "finite_prefix": "metrics",
    "frequency_response": "frequency",
    "iae": "metrics",
    "ise": "metrics",
    "itae": "metrics",
    "loop_margins": "margins",
    "nyquist_data": "frequency",
    "overshoot": "metrics",
    "rms": "metrics",
    "settling_time": "metrics",
    "steady_state_error": "metrics",
    "step_metrics": "metrics",
    "undershoot": "metrics",
}


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
