"""The loop: the diagram a case becomes, and the builder (with the toolkit compensators use).

:mod:`.diagram` is the intermediate representation handed to the simulator — elements wired by
named signals; :mod:`.builder` turns one validated case into it, along the documented topology
with its slots (``plant_input``, ``feedback``). A compensator needs only what this package
exports.
"""

from __future__ import annotations

from .builder import (
    PLANT_EXOGENOUS,
    PLANT_SIDE,
    SLOTS,
    STANDARD_RECORD,
    BuildContext,
    BuiltLoop,
    LoopBuilder,
    LoopSpec,
    build_case,
)
from .cut import ACTUATOR_COMMAND, LoopCut, OnlineCutError, cut_loop
from .diagram import (
    DISCRETISATION_METHODS,
    DelayElement,
    Diagram,
    Element,
    LTIElement,
    RLSElement,
    StaticElement,
    Term,
    signal_sum,
    summing_element,
)
from .scheduled import ScheduledLTIElement, ZeroSelection

__all__ = [
    "ACTUATOR_COMMAND",
    "DISCRETISATION_METHODS",
    "PLANT_EXOGENOUS",
    "PLANT_SIDE",
    "SLOTS",
    "STANDARD_RECORD",
    "BuildContext",
    "BuiltLoop",
    "DelayElement",
    "Diagram",
    "Element",
    "LTIElement",
    "LoopBuilder",
    "LoopCut",
    "LoopSpec",
    "OnlineCutError",
    "RLSElement",
    "ScheduledLTIElement",
    "StaticElement",
    "Term",
    "ZeroSelection",
    "build_case",
    "cut_loop",
    "signal_sum",
    "summing_element",
]
