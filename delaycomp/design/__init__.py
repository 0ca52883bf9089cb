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
    MarginComparison,
    ReductionResult,
    compare_margins,
    controller_loop_margins,
    residualize_fast_poles,
)

__all__ = [
    "TOWER_TRAINER_DEFAULTS",
    "HinfDesign",
    "MarginComparison",
    "ReductionResult",
    "compare_margins",
    "controller_loop_margins",
    "design_mixsyn",
    "export_npz",
    "export_yaml",
    "load_npz",
    "residualize_fast_poles",
    "tower_trainer_design",
]
