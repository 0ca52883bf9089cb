"""Controller design: H∞ mixed-sensitivity synthesis (thesis ch. 5.2.2) and controller reduction."""

from delaycomp.design.hinf import (
    TOWER_TRAINER_DEFAULTS,
    HinfDesign,
    design_mixsyn,
    export_npz,
    export_yaml,
    load_npz,
    tower_trainer_design,
)
from delaycomp.design.reduction import (
    LoopMargins,
    MarginComparison,
    ReductionResult,
    compare_margins,
    loop_margins,
    residualize_fast_poles,
)

__all__ = [
    "TOWER_TRAINER_DEFAULTS",
    "HinfDesign",
    "LoopMargins",
    "MarginComparison",
    "ReductionResult",
    "compare_margins",
    "design_mixsyn",
    "export_npz",
    "export_yaml",
    "load_npz",
    "loop_margins",
    "residualize_fast_poles",
    "tower_trainer_design",
]
