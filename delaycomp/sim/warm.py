"""Fill numba's on-disk cache of the simulation kernel (and of the batched frequency kernels):
``python -m delaycomp.sim.warm``.

The kernel (:func:`delaycomp.sim.kernel.step_loop`, ``@njit(cache=True)``) is compiled on its
first call and cached beside the module; every later process loads it in ~0.2 s. On a cold
machine several processes started at once (``make figures``: the sweep workers and the run
workers) would each compile it (~1.5 s of CPU apiece) before the first has written the cache.
``make figures`` runs this while the H∞ synthesis it waits for anyway runs on the other core.

One tiny loop is enough: the kernel is one function compiled for its argument types, which do
not depend on the loop (every branch, the RLS family included, is compiled with it).
"""

from __future__ import annotations

import time

__all__ = ["main", "warm"]

_LOOP = """
name: warm
time: {dt: 0.05, t_end: 1.0}
plant: {type: tf, num: [1.0], den: [1.0, 1.0]}
controller: {type: tf, num: [1.0, 1.0], den: [1.0, 0.0], discretization: tustin}
reference: {type: step}
delay: {type: constant, tau: 0.1}
analysis: {margins: false}
compensators:
  - {type: adaptive_smith, tau_max: 0.2, model: {type: tf, num: [1.0], den: [1.0, 1.0]}}
"""


def warm() -> float:
    """Simulate the tiny loop once (compiling or loading the kernel); the wall time, s."""
    from ..runner import simulate
    from ..scenario import parse_scenario

    t0 = time.perf_counter()
    simulate(parse_scenario(_LOOP))
    # and the batched frequency kernels of the Monte Carlo sweeps (figs 5.4, 5.8)
    import numpy as np

    from ..analysis.frequency import batch_frequency_response
    from ..analysis.margins import batch_margins

    w = np.geomspace(0.1, 10.0, 16)
    for dt in (None, 0.05):
        H = batch_frequency_response(np.array([[2.0]]), np.array([[1.0, 1.0, 0.0]]), w, dt=dt)
        batch_margins(H, w)
    return time.perf_counter() - t0


def main() -> None:
    print(f"simulation kernel ready ({warm():.2f} s)")


if __name__ == "__main__":
    main()
