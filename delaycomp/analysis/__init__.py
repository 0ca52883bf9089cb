"""Loop analysis: frequency response, Nyquist/Bode data, stability margins, trace metrics.

Pure numpy/scipy/python-control (plus the numba kernels of the batched Monte Carlo paths); it
imports nothing from the simulation or plotting parts of :mod:`delaycomp`.

* :mod:`.frequency` -- L(jω), default grids, Bode and Nyquist data (winding-number count),
  batched Horner evaluation;
* :mod:`.margins` -- gain/phase/delay margins with every crossover, batched margins;
* :mod:`.metrics` -- IAE, ISE, ITAE, overshoot, settling time, ... of one trace.
"""

from .frequency import (
    BodeData,
    NyquistData,
    batch_frequency_response,
    bode_data,
    default_grid,
    frequency_response,
    nyquist_data,
)
from .margins import Margins, batch_margins, loop_margins
from .metrics import (
    FinitePrefix,
    finite_prefix,
    iae,
    ise,
    itae,
    overshoot,
    rms,
    settling_time,
    steady_state_error,
    step_metrics,
    undershoot,
)

__all__ = [
    "BodeData",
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
