"""Built-in blocks. Importing this package registers them (see :mod:`delaycomp.registry`)."""

from . import (  # noqa: F401  (registration side effects)
    cdob,
    delay,
    delay_smith,
    dob,
    dob_delayed,
    dob_online,
    dob_oracle,
    feedforward,
    lti,
    noise,
    nonlinear,
    scheduled_lti,
    smith,
    sources,
)
from .base import (
    Block,
    Compensator,
    DelayBlock,
    LTIBlock,
    Nonlinearity,
    Params,
    Source,
)

__all__ = [
    "Block",
    "Compensator",
    "DelayBlock",
    "LTIBlock",
    "Nonlinearity",
    "Params",
    "Source",
]
