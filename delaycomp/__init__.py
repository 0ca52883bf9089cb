"""delaycomp — time-delay and disturbance compensation experiments for linear NMP loops.

The data flow, one stage per module::

    load_scenario(path) -> Scenario -> build_case(case) -> Diagram -> compile -> kernel
        -> simulate(scenario) -> SimResult -> write_traces(...) -> plot / report

Public API: :func:`load_scenario`, :func:`simulate`, :func:`write_traces`, :func:`read_traces`,
:func:`plot_traces`, :func:`write_report`.
"""

from __future__ import annotations

from ._version import __version__

__all__ = [
    "__version__",
    "load_scenario",
    "plot_traces",
    "read_traces",
    "run_scenario",
    "simulate",
    "write_report",
    "write_traces",
]


def __getattr__(name):
    # Lazy imports keep `import delaycomp` (and the CLI's --help) fast: numba and python-control
    # load only when a stage that needs them is used.
    if name == "load_scenario":
        from .scenario import load_scenario
        return load_scenario
    if name in ("simulate", "run_scenario"):
        from . import runner
        return getattr(runner, name)
    if name in ("write_traces", "read_traces"):
        from . import traces
        return getattr(traces, name)
    if name == "plot_traces":
        from .figures import plot_traces
        return plot_traces
    if name == "write_report":
        from .report import write_report
        return write_report
    raise AttributeError(f"module 'delaycomp' has no attribute {name!r}")
