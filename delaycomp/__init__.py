"""delaycomp — time-delay and disturbance compensation experiments for linear NMP loops.

The data flow, one stage per package::

    load_scenario(path) -> Scenario -> blocks -> build_case(case) -> Diagram -> compile -> kernel
        -> simulate(scenario) -> SimResult -> write_traces(...) -> traces.h5 -> figures, report

Public API: :func:`load_scenario`, :func:`simulate`, :func:`write_traces`, :func:`read_traces`,
:func:`plot_traces`, :func:`run_scenario`, :func:`run_sweep`, :func:`write_report`.
"""

from __future__ import annotations

from ._version import __version__

__all__ = [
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
    # only when a stage that needs them is used. Everything comes through the API module, which
    # registers the built-in blocks.
    if name in ("load_scenario", "plot_traces", "read_traces", "run_scenario", "run_sweep",
                "simulate", "write_traces"):
        from . import api

        return getattr(api, name)
    if name == "write_report":
        from .report import write_report

        return write_report
    raise AttributeError(f"module 'delaycomp' has no attribute {name!r}")
