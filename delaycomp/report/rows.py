"""The report's rows: :class:`Row`, the verdicts, the row-builder registry, and the readings of a
trace that several chapters share (status, peak, settling time, the delay of a case)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from typing import Any

import numpy as np

from ..traces import CaseTrace, TraceFile
from .thesis_values import ThesisValue

__all__ = [
    "BY_CONSTRUCTION",
    "CLOSE_RATIO_TOL",
    "DIFFERS",
    "INPUT",
    "MATCH",
    "MISSING",
    "NO_COMPARISON",
    "ROW_BUILDERS",
    "SETTLING_KEYS",
    "UNEXPLAINED",
    "VERDICTS",
    "WHY",
    "Row",
    "RowBuilder",
    "WhyRule",
    "compare_number",
    "confidence_text",
    "margin_text",
    "max_delay_of",
    "maybe_float",
    "num_text",
    "on_margins",
    "peak_of",
    "ratio_claim",
    "register_rows",
    "settling_time_of",
    "split_by_delay",
    "status_row",
    "status_text",
]

#: Our reading of "close to the undelayed response" (the thesis gives no number): the peak of y
#: with the delay within this relative distance of the undelayed peak (1 %, as
#: tests/test_thesis_figures.py asks of fig 6.6).
CLOSE_RATIO_TOL = 0.01

#: Metric names a settling time may be stored under (the first present is used), seconds.
SETTLING_KEYS = ("settling_time", "settling_time_s", "t_settle", "ts", "settling_s")

MATCH = "match"
DIFFERS = "differs"
MISSING = "missing"
#: A quantity the scenario sets (a delay, a run count): equal to the thesis's by configuration,
#: which says nothing about a result.
INPUT = "input"
#: A result that follows from how the case is built (GM ∞ of Q/(1 − Q) for a binomial Q of order
#: ≤ 2; 6 dB inner-loop margin when τ_Q is chosen for 6 dB): true, but no evidence of anything
#: else.
BY_CONSTRUCTION = "by construction"
NO_COMPARISON = "—"
#: Verdict order of the report's counts.
VERDICTS = (MATCH, DIFFERS, INPUT, BY_CONSTRUCTION, MISSING, NO_COMPARISON)

UNEXPLAINED = "not yet explained — add the measured reason to `delaycomp.report.rows.WHY`"


@dataclass(frozen=True)
class Row:
    """One line of a scenario's table.

    Attributes
    ----------
    rule : str
        Rule id, ``<scenario>.<quantity>`` (e.g. ``fig5_3.gm``); the key into :data:`WHY`.
    quantity : str
        What is compared (with the case, when per case).
    thesis : str
        The thesis value or claim, with unit and tolerance (``—`` when it states none).
    ours : str
        Our value, read from the trace file.
    difference : str
        Ours − thesis (``—`` when there is nothing to subtract).
    verdict : str
        One of :data:`VERDICTS`: ``match`` (by the stated criterion), ``differs``, ``input``
        (a configured value), ``by construction``, ``missing`` (not in the trace file) or
        ``—`` (nothing to compare).
    case : str or None
        The case the row is about.
    why : str
        Reason for a difference (filled from :data:`WHY` for ``differs``/``missing`` rows).
    criterion : str
        What a ``match`` was judged by (a tolerance, a reading of a claim), or what a
        ``by construction`` result follows from; required for both.
    """

    rule: str
    quantity: str
    thesis: str
    ours: str
    difference: str = NO_COMPARISON
    verdict: str = NO_COMPARISON
    case: str | None = None
    why: str = ""
    criterion: str = ""

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"row {self.rule}: unknown verdict {self.verdict!r}")
        if self.verdict in (MATCH, BY_CONSTRUCTION) and not self.criterion:
            raise ValueError(f"row {self.rule} ({self.quantity}): a {self.verdict!r} verdict "
                             "must state its criterion")


#: Why-text for a differing row: a string, or ``f(trace_file, row) -> str`` when the reason is
#: computed from the trace. Keyed by :attr:`Row.rule`.
WhyRule = str | Callable[[TraceFile, Row], str]

WHY: dict[str, WhyRule] = {}

RowBuilder = Callable[[TraceFile], list[Row]]

#: Scenario name → row builders, called in registration order.
ROW_BUILDERS: dict[str, list[RowBuilder]] = {}


def register_rows(*scenarios: str) -> Callable[[RowBuilder], RowBuilder]:
    """Decorator: ``builder(trace_file) -> list[Row]`` adds rows to the tables of ``scenarios``."""
    def deco(fn: RowBuilder) -> RowBuilder:
        for name in scenarios:
            ROW_BUILDERS.setdefault(name, [])
            if fn not in ROW_BUILDERS[name]:
                ROW_BUILDERS[name].append(fn)
        return fn
    return deco


# --------------------------------------------------------------------------------------------
# Comparing numbers
# --------------------------------------------------------------------------------------------

def compare_number(rule: str, quantity: str, tv: ThesisValue, ours: float | None, *,
                   case: str | None = None) -> Row:
    """A row comparing our number with a numeric thesis value within its stated tolerance.

    Parameters
    ----------
    rule : str
        Rule id of the row.
    quantity : str
        Row label.
    tv : ThesisValue
        Numeric thesis value (``tol`` 0 means compared exactly, to 1e-9 relative).
    ours : float or None
        Our value in ``tv.unit`` (None/NaN: not in the trace file).
    case : str, optional
    """
    unit = f" {tv.unit}" if tv.unit else ""
    thesis = f"{tv.stated or num_text(tv.value)}{unit}"
    if tv.tol:
        thesis += f" (±{num_text(tv.tol)})"
    if ours is None or (isinstance(ours, float) and math.isnan(ours)):
        return Row(rule, quantity, thesis, "not recorded", NO_COMPARISON, MISSING, case)
    ours = float(ours)
    # Measured values get two digits more than the thesis prints (enough to see how close the
    # match is); set-up values (tol 0) are shown as they are.
    digits = _decimals(tv.stated) + 2
    ours_s = (_fixed(ours, digits) if tv.tol else num_text(ours)) + unit
    # a set-up value (tol 0) equal to the thesis's is an input, not a match
    agree = INPUT if tv.tol == 0.0 else MATCH
    criterion = ("set by the scenario to the thesis's value" if tv.tol == 0.0 else
                 f"|ours − thesis| ≤ {num_text(tv.tol)}{unit}, half a unit of the printed "
                 "last digit")
    if math.isinf(ours) or math.isinf(tv.value):
        same = ours == tv.value
        diff = "0" if same else "∞"
        return Row(rule, quantity, thesis, ours_s, diff, agree if same else DIFFERS, case,
                   criterion="both infinite" if same else "")
    diff = ours - tv.value
    tol = tv.tol if tv.tol else 1e-9 * max(1.0, abs(tv.value))
    verdict = agree if abs(diff) <= tol else DIFFERS
    if diff == 0.0:
        diff_s = "0"
    else:
        diff_s = (_fixed(diff, digits, sign=True) if tv.tol else f"{diff:+.4g}") + unit
        if tv.value:
            rel = diff / tv.value * 100.0
            diff_s += f" ({rel:+.0f} %)" if abs(rel) >= 100 else f" ({rel:+.2g} %)"
    return Row(rule, quantity, thesis, ours_s, diff_s, verdict, case,
               criterion=criterion if verdict != DIFFERS else "")


def margin_text(margins, text: str) -> str:
    """``text`` (a printed margin value), or "unstable (Z = …)" in its place when the loop is
    unstable: the crossings of an unstable loop are no margins."""
    bad = None if margins is None else margins.unstable_text()
    return bad if bad is not None else text


def on_margins(row: Row, margins) -> Row:
    """A margin row judged on a loop that may be unstable: then its crossings are no margins —
    the row shows "unstable (Z = …)", no difference, and differs (whatever the numbers said)."""
    bad = None if margins is None else margins.unstable_text()
    if bad is None:
        return row
    return dataclasses.replace(row, ours=bad, difference=NO_COMPARISON, verdict=DIFFERS,
                               criterion="", why=f"the loop is {bad}: its crossings are no "
                                                 "margins")


def ratio_claim(close: bool, stable: bool) -> str:
    if close:
        return f"close to undelayed (ours: within ±{CLOSE_RATIO_TOL:.0%})"
    return "— (stable, no number)" if stable else "— (grows without bound)"


def status_text(c: CaseTrace) -> str:
    """A case's status in words. A diverged case is described by how fast it grows — the
    envelope's fitted rate and the loop analysis's rightmost closed-loop pole, properties of the
    loop — with the bound-dependent crossing time after them."""
    if c.status == "failed":
        reason = str(getattr(c, "reason", "") or "").strip()
        return "failed" + (f": {reason}" if reason else "")
    if c.status != "diverged":
        span = f" within {num_text(c.t[-1])} s" if c.t.size else ""
        return f"{c.status} (no divergence{span})"
    parts = []
    rate = maybe_float(c.metrics.get("growth_rate"))
    if rate is not None:
        sig = (c.attrs or {}).get("growth_signal") or "y"
        parts.append(f"|{sig}| grows like e^({num_text(rate)}·t) (fitted envelope)")
    m, where = c.margins, ""
    pole = maybe_float(getattr(m, "max_real_pole", None)) if m is not None else None
    if pole is None or pole <= 0:
        # the analysed loop may be stable (or idealised) while a part of the loop is not: the
        # rightmost pole of any unstable analysed sub-loop
        for name, loop in (c.loops or {}).items():
            lm = (loop or {}).get("margins")
            lp = maybe_float(getattr(lm, "max_real_pole", None)) if lm is not None else None
            if lm is not None and lm.stable is False and lp is not None and lp > 0 and \
                    (pole is None or pole <= 0 or lp > pole):
                m, pole, where = lm, lp, f" of the loop {name}"
    if pole is not None and pole > 0:
        freq = maybe_float(getattr(m, "max_real_pole_freq", None)) or 0.0
        text = (f"closed-loop pole{where} {num_text(pole)}"
                + (f" ± {num_text(freq)}j" if freq else ""))
        tau = c.signals.get("tau")
        if tau is not None and tau.size and np.ptp(tau[np.isfinite(tau)]) > 0:
            # a varying delay has no closed-loop pole: the analysis froze it at one value
            text += f" (the loop with τ frozen at {num_text(m.delay_s)} s)"
        parts.append(text)
    crossed = c.divergence_text() or "diverged"
    return ("diverging: " + "; ".join(parts) + f" — {crossed}") if parts else crossed


def status_row(rule: str, c: CaseTrace, claim: str, expect_stable: bool) -> Row:
    ours = status_text(c)
    if c.status == "failed":
        return Row(rule, f"status ({c.name})", claim, ours, NO_COMPARISON, MISSING, c.name,
                   why="a numerical fault stopped the run (docs/methods/simulation_kernel.md, "
                   "'Non-finite values')" if c.t.size else "the case failed to build: nothing ran")
    ours_stable = c.status != "diverged"
    horizon = f"{num_text(c.t[-1])} s" if c.t.size else "the run"
    criterion = (f"no divergence within the simulated {horizon} (stability beyond it is the "
                 "loop analysis's)" if expect_stable else
                 "the run diverged (|signal| beyond the divergence bound)")
    return Row(rule, f"status ({c.name})", claim, ours, NO_COMPARISON,
               MATCH if ours_stable == expect_stable else DIFFERS, c.name, criterion=criterion)


def split_by_delay(tf: TraceFile) -> tuple[list[CaseTrace], list[CaseTrace]]:
    """(undelayed cases, delayed cases), by the recorded delay signal ``tau``."""
    refs, delayed = [], []
    for c in tf.cases.values():
        tau = max_delay_of(c)
        (refs if tau is not None and tau == 0.0 else delayed).append(c)
    return refs, delayed


def max_delay_of(c: CaseTrace) -> float | None:
    tau = c.signals.get("tau")
    if tau is not None and tau.size and np.isfinite(tau).any():
        return float(np.nanmax(tau))
    if c.margins is not None:
        return maybe_float(c.margins.delay_s)
    return None


def peak_of(c: CaseTrace) -> float | None:
    """The peak of y: max |y| (one definition everywhere, as the ``peak`` metric)."""
    y = c.signals.get("y")
    if y is None:
        return None
    finite = y[np.isfinite(y)]
    return float(np.max(np.abs(finite))) if finite.size else None


def settling_time_of(c: CaseTrace) -> float | None:
    for key in SETTLING_KEYS:
        if key in c.metrics:
            return maybe_float(c.metrics[key])
    return None


def maybe_float(v: Any) -> float | None:
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(f) else f


def _decimals(stated: str) -> int:
    try:
        exponent = Decimal(stated).as_tuple().exponent
    except InvalidOperation:  # "infinite" and other words: one decimal
        return 1
    return max(0, -int(exponent)) if isinstance(exponent, int) else 1


def _fixed(v: float, decimals: int, *, sign: bool = False) -> str:
    if math.isinf(v):
        return ("+" if sign and v > 0 else "") + ("∞" if v > 0 else "−∞")
    return f"{v:+.{decimals}f}" if sign else f"{v:.{decimals}f}"


def num_text(v: Any) -> str:
    if isinstance(v, (int, float, np.integer, np.floating)):
        v = float(v)
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        return f"{v:.4g}"
    return str(v)


def confidence_text(c, *, track_from: float, tol: float) -> str | None:
    """How a case's delay confidence sorts its estimate (from ``track_from`` on, s): the share
    of the time held (``smith/tau_held``; else confidence below 0.5) and the share within
    ``tol`` of τ(t) when confident and when not; None without ``smith/tau_confidence``."""
    conf, th, tau = (c.signals.get(k) for k in ("smith/tau_confidence", "smith/tau_hat", "tau"))
    if conf is None or th is None or tau is None:
        return None
    m = (c.t >= track_from) & (tau > 0)
    if not m.any():
        return None
    held = c.signals.get("smith/tau_held")
    unsure = (held[m] == 1.0) if held is not None else (conf[m] < 0.5)
    ok = np.abs(th[m] - tau[m]) <= tol * tau[m]
    text = (f"{'held' if held is not None else 'confidence < 0.5'} {np.mean(unsure) * 100:.0f} % "
            f"of the time; median confidence {np.median(conf[m]):.2f}")
    parts = [f"{what}: within {tol * 100:g} % {np.mean(ok[sel]) * 100:.0f} % of that time"
             for what, sel in (("confident", ~unsure), ("not", unsure)) if sel.any()]
    return text + ("; " + ", ".join(parts) if parts else "")
