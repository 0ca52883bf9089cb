"""Reproduction rows for thesis ch. 7 (Figs 7.5, 7.6): NMP-DOB and adaptive SP combined.

Imported by :mod:`delaycomp.report` for its registrations. The thesis states no numbers for these
figures, only claims (ids ``fig7_5.*``, ``fig7_6.*`` in :mod:`delaycomp.report.thesis_values`): the adaptive
SP alone "is not sufficient", the combination "exhibits better tracking performance". The rows set
each case's status, the swing of y under d = sin t and the delay estimate τ̂ while the disturbance
acts beside those claims. A bounded swing of ±27 around a unit step is *bounded, not tracking*:
the rows say so (our reading of "tracking": y within 2 % of the step at the end of the run).
"""

from __future__ import annotations

import numpy as np

from ..traces import CaseTrace, TraceFile
from .rows import (
    DIFFERS,
    MATCH,
    MISSING,
    NO_COMPARISON,
    WHY,
    Row,
    compare_number,
    max_delay_of,
    num_text,
    register_rows,
)
from .thesis_values import THESIS_VALUES

__all__ = ["SWING_WINDOW", "TRACK_BAND", "swing"]

#: The swing is read over the last this many seconds of the run (after the start-up transients).
SWING_WINDOW = 50.0
#: Our reading of "tracking" at a unit step: |y − 1| within this over the swing window (2 %).
TRACK_BAND = 0.02
#: The delay estimate is summarised from this time on (after the first τ).
TAU_HAT_FROM = 50.0

_TRACK_WHY = ("no case tracks under d = sin t at τ = 10 s: the NMP-DOB's MP approximation "
              "(eq. 5-9, Q = 1/(0.1683 s + 1)²) leaves a ±27 swing at 1 rad/s — the same NMP-DOB "
              "without any delay (Fig 5.10) leaves ±34–37, so the residual is the approximation's "
              "limit, not the delay; the DOB on the controller side is worse at 1 rad/s (its "
              "estimate reaches the plant τ late: |1 − Q(j)e^(−j10)| = 1.77). The combination is "
              "better than the adaptive SP alone in being bounded where that diverges. The swing's "
              "centre, 0.838, is A(0)/N_P(0) of (5-9): the thesis's SP closes the loop on "
              "y_n = P_n·u while the DOB makes the plant act as Pm = P_n·A/N_P (the map shows it "
              "at every delay and plant, without the disturbance)")
_TAU_WHY = ("the adaptive SP's FIR fits y ≈ FIR(y_n) to data the disturbance moves: y − y_n is "
            "dominated by the ±27 disturbance response, which no delayed copy of y_n explains, so "
            "the taps' argmax sits at 0 or at the bound tau_max; a dead zone (30) keeps the loop "
            "bounded but leaves τ̂ ≈ 6.5 s, a freeze (freeze_above 5 or 40) stops learning before "
            "the predictor is formed and the loop diverges")


def swing(c: CaseTrace, window: float = SWING_WINDOW) -> tuple[float, float] | None:
    """``(half peak-to-peak, mean)`` of y over the last ``window`` s; None if not recorded."""
    y = c.signals.get("y")
    if y is None or not y.size or not c.t.size:
        return None
    m = (c.t >= c.t[-1] - window) & np.isfinite(y)
    if not m.any():
        return None
    return float(np.ptp(y[m]) / 2.0), float(np.mean(y[m]))


def _status(c: CaseTrace) -> str:
    if c.status == "diverged":
        return "diverged" + (f" at {num_text(c.diverged_at)} s" if c.diverged_at is not None else "")
    return f"{c.status} (no divergence within {num_text(c.t[-1])} s)" if c.t.size else c.status


def _tracks(c: CaseTrace) -> bool:
    if c.status == "diverged":
        return False
    y = c.signals.get("y")
    if y is None or not y.size:
        return False
    m = c.t >= c.t[-1] - SWING_WINDOW
    return bool(np.all(np.abs(y[m] - 1.0) <= TRACK_BAND))


def _swing_row(rule: str, c: CaseTrace, claim: str = NO_COMPARISON) -> Row:
    sw = swing(c)
    if sw is None:
        return Row(rule, f"swing of y ({c.name})", claim, "not recorded", verdict=MISSING,
                   case=c.name)
    if c.status == "diverged":
        ours = (f"diverged at {num_text(c.diverged_at)} s: no swing (peak |y| "
                f"{num_text(np.nanmax(np.abs(c.signals['y'])))} up to then)")
    else:
        y = c.signals["y"]
        after = c.t >= 20.0
        worst = float(np.nanmax(np.abs(y[after] - 1.0))) if after.any() else float("nan")
        ours = (f"±{num_text(sw[0])} around {num_text(sw[1])} over the last {num_text(SWING_WINDOW)} s; max "
                f"|y − 1| after 20 s = {num_text(worst)}: "
                + ("tracking" if _tracks(c) else "bounded, not tracking"))
    return Row(rule, f"swing of y under d = sin t ({c.name})", claim, ours, case=c.name)


def _tau_hat_row(rule: str, c: CaseTrace) -> Row | None:
    th = c.signals.get("smith/tau_hat")
    if th is None:
        return None
    tau = c.signals.get("tau")
    true = num_text(float(np.nanmax(tau))) if tau is not None and tau.size else "?"
    m = (c.t >= TAU_HAT_FROM) & np.isfinite(th)
    if not m.any():
        ours = (f"run stopped before {num_text(TAU_HAT_FROM)} s; last τ̂ = {num_text(th[-1])} s"
                if th.size else "not recorded")
        return Row(rule, f"delay estimate τ̂ under the disturbance ({c.name})", NO_COMPARISON,
                   ours, case=c.name)
    v = th[m]
    ok = bool(np.all(np.abs(v - float(true)) <= 0.1 * float(true))) if true != "?" else False
    ours = (f"after {num_text(TAU_HAT_FROM)} s: min {num_text(np.min(v))}, median {num_text(np.median(v))}, max "
            f"{num_text(np.max(v))}, final {num_text(v[-1])} s (τ = {true} s)")
    return Row(rule, f"delay estimate τ̂ under the disturbance ({c.name})",
               "“without the need for actual delay measurement” (ours: τ̂ within 10 % of τ)",
               ours, NO_COMPARISON if ok else f"{float(np.median(v)) - float(true):+.3g} s "
               "(median)", MATCH if ok else DIFFERS, c.name,
               criterion=f"τ̂ within 10 % of τ the whole time after {num_text(TAU_HAT_FROM)} s")


# --------------------------------------------------------------------------------------------
# Fig 7.5
# --------------------------------------------------------------------------------------------

@register_rows("fig7_5")
def _fig7_5_rows(tf: TraceFile) -> list[Row]:
    beh = THESIS_VALUES["fig7_5.behaviour"]
    tv = THESIS_VALUES["fig7_5.tau"]
    cases = tf.cases
    rows: list[Row] = []
    for name, c in cases.items():
        rows.append(compare_number("fig7_5.tau", f"input delay τ ({name})", tv,
                                   max_delay_of(c), case=name))
    if "no_sp" in cases:
        rows.append(Row("fig7_5.status", "status (no_sp)",
                        "— (red; without an SP the loop loses its stability at τ = 10 s, Fig 6.8)",
                        _status(cases["no_sp"]), case="no_sp"))
    asp = cases.get("adaptive_sp")
    if asp is not None:
        tracks = _tracks(asp)
        rows.append(Row("fig7_5.behaviour", "adaptive SP alone under τ = 10 s and d = sin t",
                        f"“{beh.value}” (ours: it does not track the step)",
                        _status(asp) + ("; tracks" if tracks else "; does not track"),
                        NO_COMPARISON, DIFFERS if tracks else MATCH, "adaptive_sp",
                        criterion=f"not within {TRACK_BAND * 100:g} % of the step over the last "
                                  f"{num_text(SWING_WINDOW)} s (or diverged)"))
        row = _tau_hat_row("fig7_5.tau_hat", asp)
        if row is not None:
            rows.append(row)
    for c in cases.values():
        rows.append(_swing_row("fig7_5.swing", c))
    return rows


# --------------------------------------------------------------------------------------------
# Fig 7.6
# --------------------------------------------------------------------------------------------

_PLACEMENT = {"dob": "NMP-DOB at the plant (inside the delay)",
              "dob_delayed": "NMP-DOB on the controller side (Fig 1.6/7.1)"}


@register_rows("fig7_6")
def _fig7_6_rows(tf: TraceFile) -> list[Row]:
    beh = THESIS_VALUES["fig7_6.behaviour"]
    alone = THESIS_VALUES["fig7_5.behaviour"]
    cases = tf.cases
    rows: list[Row] = []
    for c in cases.values():
        claim = NO_COMPARISON
        if c.name == "adaptive_sp":
            claim = f"red: “{alone.value}”"
        elif c.name == "dob_adaptive_sp":
            claim = "blue: the new control structure"
        rows.append(Row("fig7_6.status", f"status ({c.name})", claim, _status(c), case=c.name))
    for c in cases.values():
        rows.append(_swing_row("fig7_6.swing", c))
    for c in cases.values():
        row = _tau_hat_row("fig7_6.tau_hat", c)
        if row is not None:
            rows.append(row)
    asp, comb = cases.get("adaptive_sp"), cases.get("dob_adaptive_sp")
    if comb is not None:
        bounded = comb.status != "diverged"
        alone_bounded = asp is not None and asp.status != "diverged"
        if asp is not None:
            better = bounded and not alone_bounded
            rows.append(Row("fig7_6.better", "combined (dob_adaptive_sp) against the adaptive SP "
                            "alone (adaptive_sp)", "“better” (ours: bounded where the other "
                            "diverges)", f"combined: {_status(comb)}; alone: {_status(asp)}",
                            NO_COMPARISON, MATCH if better else DIFFERS, "dob_adaptive_sp",
                            criterion="the combined case stays bounded where the adaptive SP "
                                      "alone diverges"))
        tracks = _tracks(comb)
        sw = swing(comb)
        ours = ("diverged" if not bounded else
                ("tracks" if tracks else f"bounded, NOT tracking: ±{num_text(sw[0])} around "
                 f"{num_text(sw[1])}" if sw else "not recorded"))
        rows.append(Row("fig7_6.tracking", "tracking of the unit step (dob_adaptive_sp)",
                        f"“{beh.value}” (ours: |y − 1| ≤ {TRACK_BAND * 100:g} % over the last "
                        f"{num_text(SWING_WINDOW)} s)", ours, NO_COMPARISON,
                        MATCH if tracks else DIFFERS, "dob_adaptive_sp",
                        criterion=f"|y − 1| ≤ {TRACK_BAND * 100:g} % over the last "
                                  f"{num_text(SWING_WINDOW)} s"))
    for c in cases.values():
        if c.name.startswith("dob_delayed"):
            placement = _PLACEMENT["dob_delayed"]
        elif c.name.startswith("dob"):
            placement = _PLACEMENT["dob"]
        else:
            continue
        rows.append(Row("fig7_6.placement", f"DOB placement ({c.name})", NO_COMPARISON,
                        placement, case=c.name))
    for c in cases.values():
        y = c.signals.get("y")
        ok = y is not None and np.isfinite(y).any()
        rows.append(Row("fig7_6.peak", f"peak |y| ({c.name})", NO_COMPARISON,
                        num_text(float(np.nanmax(np.abs(y)))) if ok else "not recorded",
                        case=c.name))
    return rows


WHY.update({
    "fig7_6.tracking": _TRACK_WHY,
    "fig7_6.tau_hat": _TAU_WHY,
    "fig7_5.tau_hat": _TAU_WHY,
    "fig7_6.better": ("the combination diverges too here: see the status rows (the estimator "
                      "settings λ = 0.999, P0 = 1e2 are needed)"),
})
