"""Simulation: a :class:`~delaycomp.loop.Diagram` → compiled flat arrays → one numba kernel call.

>>> compiled = compile_diagram(diagram)      # discretise, order, solve algebraic loops
>>> result = run_compiled(compiled)          # one kernel call per case: a KernelResult
>>> result = simulate_diagram(diagram)       # both
>>> result.estimates["rls"]["theta_final"]   # an RLSElement's final estimate

:mod:`.compile` (diagram → arrays), :mod:`.kernel` (the numba interpreter, numbers only),
:mod:`.run` (allocate state, call the kernel, gather the result).
"""

from __future__ import annotations

from ..loop import Diagram
from ..results import KernelResult
from .compile import CompiledLoop, compile_diagram
from .run import KERNEL_STATE, aligned_zeros, allocate_state, run_compiled

__all__ = [
    "KERNEL_STATE",
    "CompiledLoop",
    "aligned_zeros",
    "allocate_state",
    "compile_diagram",
    "run_compiled",
    "simulate_diagram",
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
