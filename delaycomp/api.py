"""The whole pipeline in one call each — what the CLI runs: scenario → simulate → traces → figure.

>>> from delaycomp.api import run_scenario
>>> result, trace_path, figure_paths = run_scenario("configs/fig6_8.yaml")

Importing this module registers the built-in blocks (``delaycomp.blocks``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path

from . import blocks  # noqa: F401  (registers the built-in blocks)
from .errors import TraceError
from .figures import plot_traces
from .runner import simulate as _simulate_scenario
from .scenario import Scenario, load_scenario
from .sweeps.study import SweepResult
from .sweeps.study import run_sweep as _run_sweep_file
from .traces import read_traces, write_traces

__all__ = [
    "load_scenario",
    "plot_traces",
    "read_traces",
    "run_scenario",
    "run_sweep",
    "simulate",
    "warm_kernels",
    "write_traces",
]


def run_scenario(path, *, overrides: Sequence[str] = (), fast: bool = False, out_dir=None,
                 plot: bool = True, cache_dir: str | None = None, progress=None,
                 max_memory: int | None = None):
    """Load, simulate, write ``results/<scenario>/traces.h5`` and render its figure.

    Parameters
    ----------
    path : path-like
        The scenario file.
    overrides : sequence of str
        ``--set key.path=value`` overrides.
    fast : bool
        Merge the scenario's ``fast:`` overrides.
    out_dir : path-like, optional
        Default ``results/<scenario>/``.
    plot : bool
        Render the figure (PNG and PDF) beside the trace file.
    cache_dir : str, optional
        Design cache.
    progress : callable, optional
        ``progress(case_name, case_result)`` after each case.
    max_memory : int, optional
        The resource guard's limit, bytes (default half the physical memory; see
        :func:`delaycomp.runner.simulate`): over it a
        :class:`~delaycomp.errors.ResourceError` is raised before anything is allocated.

    Returns
    -------
    (SimResult, Path, list of Path)
        The result, the trace file and the figure files. A case that could not be built is
        in the result and the file with status ``failed`` and its error as ``reason``
        (:func:`~delaycomp.runner.simulate` with ``keep_going``); the figure draws the others
        (none when every case failed).
    """
    scenario = load_scenario(path, overrides=overrides, fast=fast)
    result = _simulate_scenario(scenario, cache_dir=cache_dir, progress=progress, keep_going=True,
                                max_memory=max_memory)
    out = Path(out_dir) if out_dir is not None else Path("results") / scenario.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):  # a file where a folder must be
        raise TraceError(f"cannot make the output folder {str(out)!r}: it or a folder above "
                         "it is a file; expected a folder") from None
    trace_path = write_traces(result, out / "traces.h5")
    # a case stopped by a numerical fault has its finite prefix to draw
    drawable = any(c.status != "failed" or c.t.size for c in result.cases.values())
    figures = plot_traces(trace_path, out) if plot and drawable else []
    return result, trace_path, figures


def simulate(scenario, *, overrides: Sequence[str] = (), fast: bool = False,
             cache_dir: str | None = None, progress=None, keep_going: bool = False,
             max_memory: int | None = None):
    """Simulate every case of a scenario: a :class:`~delaycomp.scenario.Scenario`, a file, YAML
    text or a mapping (python-control systems allowed in it; :func:`load_scenario`).

    Parameters
    ----------
    scenario : Scenario, path-like, str or mapping
        What to run; anything but a ``Scenario`` is loaded with :func:`load_scenario`.
    overrides : sequence of str
        ``--set`` overrides, when ``scenario`` is loaded here.
    fast : bool
        Merge the scenario's ``fast:`` overrides, when ``scenario`` is loaded here.
    cache_dir, progress, keep_going, max_memory
        As :func:`delaycomp.runner.simulate`.

    Returns
    -------
    SimResult
        ``source`` is the file, ``"<string>"`` or ``"<dict>"``.

    Raises
    ------
    ScenarioError
        The scenario is invalid.
    ResourceError
        Its estimated footprint exceeds ``max_memory`` (a :class:`ScenarioError` too).
    TypeError
        ``overrides`` or ``fast`` with an already loaded ``Scenario``.

    Examples
    --------
    >>> import control
    >>> from delaycomp import simulate
    >>> result = simulate({"time": {"dt": 0.05, "t_end": 5.0},
    ...                    "plant": control.tf([1.0], [1.0, 1.0]),
    ...                    "controller": control.tf([1.0, 1.0], [1.0, 0.0]), "delay": 0.2})
    >>> round(float(result.cases["main"].signals["y"][-1]), 3)
    1.0
    """
    if isinstance(scenario, Scenario):
        if overrides or fast:
            raise TypeError("overrides and fast apply when a scenario is loaded; pass them to "
                            "load_scenario, or pass the file or mapping here")
    else:
        scenario = load_scenario(scenario, overrides=overrides, fast=fast)
    return _simulate_scenario(scenario, cache_dir=cache_dir, progress=progress,
                              keep_going=keep_going, max_memory=max_memory)


def run_sweep(scenario, *, plot: bool = True, **options) -> SweepResult:
    """Run a scenario's sweep (:func:`delaycomp.sweeps.study.run_sweep`, same ``options``) and
    render the sweep file's figure beside it.

    Returns
    -------
    SweepResult
        With ``figures`` filled when ``plot`` and the file has a figure.
    """
    res = _run_sweep_file(scenario, **options)
    if plot and res.drawable:
        res = dataclasses.replace(res, figures=tuple(plot_traces(res.path, res.path.parent)))
    return res


_WARM_LOOP = """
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


def warm_kernels() -> float:
    """Fill numba's on-disk cache of the simulation kernel and the batched frequency kernels.

    The kernel is compiled on its first call and cached beside its module; every later process
    loads it in ~0.2 s. Several processes started at once on a cold machine (``make figures``)
    would each compile it (~1.5 s of CPU apiece), so ``make figures`` calls this first. One tiny
    loop is enough: the kernel is one function compiled for its argument types, which do not
    depend on the loop (every branch, the RLS family included, is compiled with it).

    Returns
    -------
    float
        Wall time, s.
    """
    import numpy as np

    from .analysis import batch_frequency_response, batch_margins
    from .scenario import parse_scenario

    t0 = time.perf_counter()
    _simulate_scenario(parse_scenario(_WARM_LOOP))
    # and the batched frequency kernels of the Monte Carlo sweeps (figs 5.4, 5.8)
    w = np.geomspace(0.1, 10.0, 16)
    for dt in (None, 0.05):
        H = batch_frequency_response(np.array([[2.0]]), np.array([[1.0, 1.0, 0.0]]), w, dt=dt)
        batch_margins(H, w)
    return time.perf_counter() - t0
