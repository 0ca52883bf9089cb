"""The plant models the thesis designs for: the Tower Trainer 60 altitude loop (eq. 5-1)."""

from __future__ import annotations

__all__ = ["TOWER_TRAINER_60_DEN", "TOWER_TRAINER_60_NUM"]

#: eq. 5-1, numerator (descending powers of s): elevator angle → altitude (units not stated in
#: the thesis); one RHP zero at ≈ +12.449 rad/s.
TOWER_TRAINER_60_NUM = (-34.16, -144.4, 7047.0, 557.2)
#: eq. 5-1, denominator: the integrator and the phugoid/short-period pairs.
TOWER_TRAINER_60_DEN = (1.0, 13.18, 95.93, 14.61, 31.94, 0.0)
