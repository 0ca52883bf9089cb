"""Simulation: block diagram → compiled flat loop → numba kernel.

>>> compiled = compile_diagram(diagram)      # discretise, order, solve algebraic loops
>>> result = run_compiled(compiled)          # one kernel call per case
>>> result = simulate_diagram(diagram)       # both
>>> result.estimates["rls"]["theta_final"]   # an RLSElement's final estimate
"""

from __future__ import annotations

from delaycomp.sim.compile import CompiledLoop, compile_diagram
from delaycomp.sim.diagram import (
    DelayElement,
    Diagram,
    LTIElement,
    RLSElement,
    StaticElement,
    Term,
    signal_sum,
    summing_element,
)
from delaycomp.sim.kernel import KernelResult, run_compiled

__all__ = [
    "CompiledLoop",
    "DelayElement",
    "Diagram",
    "KernelResult",
    "LTIElement",
    "RLSElement",
    "StaticElement",
    "Term",
    "compile_diagram",
    "run_compiled",
    "signal_sum",
    "simulate_diagram",
    "summing_element",
]


def simulate_diagram(diagram: Diagram) -> KernelResult:
    """Compile and run one case: ``run_compiled(compile_diagram(diagram))``.

    Parameters
    ----------
    diagram : Diagram
        The case's block diagram.

    Returns
    -------
    KernelResult
    """
    return run_compiled(compile_diagram(diagram))
