"""delaycomp — time-delay and disturbance compensation experiments for linear NMP loops.

The data flow, one stage per package::

    load_scenario(path) -> Scenario -> blocks -> build_case(case) -> Diagram -> compile -> kernel
        -> simulate(scenario) -> SimResult -> write_traces(...) -> traces.h5 -> figures, report

Public API: :func:`load_scenario`, :func:`simulate`, :func:`write_traces`, :func:`read_traces`,
:func:`plot_traces`, :func:`run_scenario`, :func:`run_sweep`, :func:`write_report`; the step
objects :class:`Controller` and :class:`Plant` (:mod:`delaycomp.online`).
"""

from __future__ import annotations

from ._version import __version__

__all__ = [
    "Controller",
    "Plant",
    "__version__",
    "load_scenario",
    "plot_traces",
    "read_traces",
    "run_scenario",
    "run_sweep",
    "simulate",
    "write_report",
    "write_traces",
]


def __getattr__(name):
    # Lazy: `import delaycomp` (and the CLI's --help) stays fast; numba and python-control load
    # only when a stage that needs them is used (reading a trace file needs neither).
    if name in ("read_traces", "write_traces"):
        from . import traces

        return getattr(traces, name)
    if name == "plot_traces":
        from .figures import plot_traces

        return plot_traces
    if name == "load_scenario":
        from . import blocks, figures  # noqa: F401  (register the built-in blocks and figures)
        from .scenario import load_scenario

        return load_scenario
    if name in ("run_scenario", "run_sweep", "simulate"):
        from . import api

        return getattr(api, name)
    if name in ("Controller", "Plant"):
        from . import online

        return getattr(online, name)
    if name == "write_report":
        from .report import write_report

        return write_report
    raise AttributeError(f"module 'delaycomp' has no attribute {name!r}")
