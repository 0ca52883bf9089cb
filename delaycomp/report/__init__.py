"""The reproduction report (``docs/reproduction.md``), from trace files alone.

:mod:`.document` writes the page; :mod:`.rows` is the row type, the verdicts and the shared
readings of a trace; :mod:`.ch5`, :mod:`.ch6`, :mod:`.ch7` and :mod:`.maps` register the rows of
each chapter's figures (importing this package registers them all); :mod:`.thesis_values` holds
every number the thesis states, with its location.
"""

from __future__ import annotations

from . import (  # noqa: F401  (register the rows of each chapter)
    ch5,
    ch6,
    ch7,
    delay_tracking,
    maps,
    online,
)
from .document import render_report, rows_of, verdict_counts, write_report
from .rows import (
    BY_CONSTRUCTION,
    DIFFERS,
    INPUT,
    MATCH,
    MISSING,
    NO_COMPARISON,
    ROW_BUILDERS,
    VERDICTS,
    WHY,
    Row,
    register_rows,
)

__all__ = [
    "BY_CONSTRUCTION",
    "DIFFERS",
    "INPUT",
    "MATCH",
    "MISSING",
    "NO_COMPARISON",
    "ROW_BUILDERS",
    "VERDICTS",
    "WHY",
    "Row",
    "register_rows",
    "render_report",
    "rows_of",
    "verdict_counts",
    "write_report",
]
