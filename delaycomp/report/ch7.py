"""Reproduction rows for thesis ch. 7 (Figs 7.5, 7.6): NMP-DOB and adaptive SP combined.

The thesis states claims, not numbers: the adaptive SP alone "is not sufficient", the combination
"exhibits better tracking performance", the result "resembles the nominal system behavior"
(abstract). The rows compare like with like — cases with the same estimator settings over the
same horizon, each row naming them — and read each claim by a stated criterion. A bounded swing
of ±27 around a unit step is *bounded, not tracking*. Importing this module registers the rows.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..traces import CaseTrace, TraceFile
from .disturbance import dob_design, q_bandwidth_reason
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

__all__ = ["RESEMBLE_BAND", "SWING_WINDOW", "TRACK_BAND", "envelope_growth", "swing"]

#: The swing is read over the last this many seconds of the run (after the start-up transients).
SWING_WINDOW = 50.0
#: Our reading of "tracking" at a unit step: |y − 1| within this over the swing window (2 %).
TRACK_BAND = 0.02
#: Our reading of "resembles the nominal behaviour": |y − 1| within this over the window (10 %).
RESEMBLE_BAND = 0.1
#: The delay estimate is summarised from this time on (after the first τ and its transient).
TAU_HAT_FROM = 50.0
#: A bounded run still counts as growing when max |y| rises by more than this factor from each
#: of its last GROWTH_WINDOWS windows of GROWTH_WINDOW s to the next (an unstable linear loop
#: here grows ×3–10 per 25 s; a bounded adaptive case's envelope wanders by less than ×1.5).
GROWING = 1.5
GROWTH_WINDOW = 25.0
GROWTH_WINDOWS = 3

_TAU_WHY = ("measured, not explained: without the disturbance the same combined case finds "
            "τ̂ = 10.00 s (and y → 0.838), and under d = sin t the adaptive SP alone at the same "
            "settings finds it too (τ̂ = 10 s from t ≈ 27 s); with the DOB at the plant under "
            "d = sin t τ̂ wanders between the ends of its range (0.05 s and τ_max; with τ_max = 20 s "
            "it sits at 20 s). The estimator fits y ≈ FIR(y_n); what the DOB leaves of d in y "
            "(±27 at 1 rad/s) is the part no delayed copy of y_n explains")
_CH6_TAU_WHY = ("with λ = 0.995 (the ch. 6 settings) the estimate forms (τ̂ within 1 s of τ from "
                "≈ 15 s) and is lost at ≈ 131 s (τ̂ = 0.05 s). Its memory, 1/(1 − λ) = 200 "
                "samples (10 s), against 1000 (50 s) at λ = 0.999, keeps only the "
                "disturbance-driven data once the step's transient has passed")


def swing(c: CaseTrace, window: float = SWING_WINDOW) -> tuple[float, float] | None:
    """``(half peak-to-peak, centre)`` of y over the last ``window`` s (centre = the mid-range,
    exact for a sinusoid around a constant, unlike a mean over a part period); None if not
    recorded."""
    y = c.signals.get("y")
    if y is None or not y.size or not c.t.size:
        return None
    m = (c.t >= c.t[-1] - window) & np.isfinite(y)
    if not m.any():
        return None
    hi, lo = float(np.max(y[m])), float(np.min(y[m]))
    return (hi - lo) / 2.0, (hi + lo) / 2.0


def envelope_growth(c: CaseTrace) -> float | None:
    """The growth rate σ (1/s) of max |y| over the last :data:`GROWTH_WINDOWS` windows of
    :data:`GROWTH_WINDOW` s when it rises by more than :data:`GROWING` from each window to the
    next (a response growing like e^(σt) before the run ends); None otherwise."""
    y = c.signals.get("y")
    n = GROWTH_WINDOWS
    if y is None or not c.t.size or c.t[-1] - c.t[0] < n * GROWTH_WINDOW:
        return None
    end = c.t[-1]
    peaks = []
    for k in range(n, 0, -1):
        m = (c.t >= end - k * GROWTH_WINDOW) & (c.t < end - (k - 1) * GROWTH_WINDOW) \
            & np.isfinite(y)
        if not m.any():
            return None
        peaks.append(float(np.max(np.abs(y[m]))))
    if min(peaks) <= 0 or any(b <= GROWING * a for a, b in itertools.pairwise(peaks)):
        return None
    return math.log(peaks[-1] / peaks[0]) / ((n - 1) * GROWTH_WINDOW)


def _growing(c: CaseTrace) -> bool:
    return c.status != "diverged" and envelope_growth(c) is not None


def _status(c: CaseTrace) -> str:
    if c.status == "diverged":
        return "diverged" + (f" at {num_text(c.diverged_at)} s" if c.diverged_at is not None else "")
    text = f"{c.status} (no divergence within {num_text(c.t[-1])} s)" if c.t.size else c.status
    if _growing(c):
        text += (f", but growing: max |y| ∝ e^(σt), σ ≈ {envelope_growth(c):.3g} 1/s over its "
                 f"last {num_text(GROWTH_WINDOWS * GROWTH_WINDOW)} s")
    return text


def _settings(c: CaseTrace) -> str:
    """The case's delay compensator and estimator settings, from its design record."""
    design = (c.attrs or {}).get("design") or {}
    sp = design.get("smith") or {}
    parts = []
    if "dob" in design:
        parts.append("NMP-DOB at the plant")
    if "dob_delayed" in design:
        parts.append("NMP-DOB, controller side")
    if sp.get("kind") == "adaptive":
        parts.append(f"adaptive SP (λ = {num_text(sp.get('forgetting'))}, P0 = "
                     f"{num_text(sp.get('p0'))}, τ_max = {num_text(sp.get('tau_max'))} s)")
    elif sp.get("kind") == "classical":
        parts.append("classical SP (τ_m = " + num_text(sp.get("tau_model")) + " s"
                     + (", exact model" if sp.get("model_exact") else "") + ")")
    return " + ".join(parts) or "no compensator"


def _estimator(c: CaseTrace) -> tuple | None:
    sp = ((c.attrs or {}).get("design") or {}).get("smith") or {}
    if sp.get("kind") != "adaptive":
        return None
    return tuple(sp.get(k) for k in ("forgetting", "p0", "tau_max", "sample_time", "variant"))


def _like_for_like(a: CaseTrace, b: CaseTrace) -> str:
    """'' when two cases are comparable (same horizon and step; same estimator settings where
    both adapt), else what differs."""
    if a.t.size and b.t.size and not math.isclose(a.t[-1], b.t[-1]) and \
            a.status != "diverged" and b.status != "diverged":
        return f"horizons differ ({num_text(a.t[-1])} s against {num_text(b.t[-1])} s)"
    ea, eb = _estimator(a), _estimator(b)
    if ea is not None and eb is not None and ea != eb:
        return "estimator settings differ"
    return ""


def _tracks(c: CaseTrace, band: float = TRACK_BAND) -> bool:
    if c.status == "diverged" or _growing(c):
        return False
    y = c.signals.get("y")
    if y is None or not y.size:
        return False
    m = c.t >= c.t[-1] - SWING_WINDOW
    return bool(np.all(np.abs(y[m] - 1.0) <= band))


def _peak(c: CaseTrace) -> tuple[float, float] | None:
    """(max |y|, when)."""
    y = c.signals.get("y")
    if y is None or not np.isfinite(y).any():
        return None
    i = int(np.nanargmax(np.abs(y)))
    return float(abs(y[i])), float(c.t[i])


def _swing_row(rule: str, c: CaseTrace, claim: str = NO_COMPARISON) -> Row:
    sw = swing(c)
    if sw is None:
        return Row(rule, f"swing of y ({c.name})", claim, "not recorded", verdict=MISSING,
                   case=c.name)
    if c.status == "diverged" or _growing(c):
        pk = _peak(c)
        ours = ("grows without bound: no swing" + (f" (max |y| {num_text(pk[0])} at "
                                                    f"{num_text(pk[1])} s)" if pk else ""))
    else:
        ours = (f"±{num_text(sw[0])} around {num_text(sw[1])} over the last "
                f"{num_text(SWING_WINDOW)} s: "
                + ("tracking" if _tracks(c) else "bounded, not tracking"))
    return Row(rule, f"swing of y under d = sin t ({c.name}: {_settings(c)})", claim, ours,
               case=c.name)


def _tau_hat_row(rule: str, c: CaseTrace) -> Row | None:
    th = c.signals.get("smith/tau_hat")
    if th is None:
        return None
    tau = max_delay_of(c)
    m = (c.t >= TAU_HAT_FROM) & np.isfinite(th)
    if not m.any() or tau is None:
        ours = (f"run stopped before {num_text(TAU_HAT_FROM)} s; last τ̂ = {num_text(th[-1])} s"
                if th.size else "not recorded")
        return Row(rule, f"delay estimate τ̂ under the disturbance ({c.name})", NO_COMPARISON,
                   ours, case=c.name)
    v = th[m]
    ok = bool(np.all(np.abs(v - tau) <= 0.1 * tau))
    ours = (f"after {num_text(TAU_HAT_FROM)} s: min {num_text(np.min(v))}, median "
            f"{num_text(np.median(v))}, max {num_text(np.max(v))}, final {num_text(v[-1])} s "
            f"(τ = {num_text(tau)} s)")
    return Row(rule, f"delay estimate τ̂ under the disturbance ({c.name}: {_settings(c)})",
               "“without the need for actual delay measurement” (ch. 6)", ours,
               NO_COMPARISON if ok else f"{float(np.median(v)) - tau:+.3g} s (median)",
               MATCH if ok else DIFFERS, c.name,
               criterion=f"τ̂ within 10 % of τ the whole time after {num_text(TAU_HAT_FROM)} s")


def _peak_rows(rule: str, cases) -> list[Row]:
    rows = []
    for c in cases.values():
        pk = _peak(c)
        rows.append(Row(rule, f"peak |y| ({c.name})", NO_COMPARISON,
                        f"{num_text(pk[0])} at {num_text(pk[1])} s" if pk else "not recorded",
                        case=c.name))
    return rows


def _swing_text(c: CaseTrace) -> str:
    sw = swing(c)
    if c.status == "diverged" or _growing(c) or sw is None:
        return "grows without bound"
    pk = _peak(c)
    return (f"peak |y| {num_text(pk[0])}, then ±{num_text(sw[0])} around {num_text(sw[1])}"
            if pk else f"±{num_text(sw[0])} around {num_text(sw[1])}")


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
    for c in cases.values():
        claim = ("red: loses its stability (as in Fig 6.8)" if c.name == "no_sp" else
                 "blue" if c.name == "adaptive_sp" else NO_COMPARISON)
        rows.append(Row("fig7_5.status", f"status ({c.name}: {_settings(c)})", claim,
                        _status(c), case=c.name))
    asp, exact = cases.get("adaptive_sp"), cases.get("classical_sp")
    if asp is not None:
        tracks = _tracks(asp)
        rows.append(Row("fig7_5.behaviour", f"adaptive SP alone under τ = 10 s and d = sin t "
                        f"({_settings(asp)})", f"“{beh.value}”", _swing_text(asp)
                        + ("; tracks" if tracks else "; does not track the step"),
                        NO_COMPARISON, DIFFERS if tracks else MATCH, "adaptive_sp",
                        criterion=f"“not sufficient” read as: y not within {TRACK_BAND:.0%} of "
                                  f"the step over the last {num_text(SWING_WINDOW)} s (or "
                                  "growing)"))
        if exact is not None:
            sa, se = swing(asp), swing(exact)
            bounded = not (_growing(asp) or asp.status == "diverged")
            if sa and se and bounded:
                rows.append(Row("fig7_5.cause", "what the adaptive SP leaves: its swing against "
                                "the exact classical SP's (classical_sp)", NO_COMPARISON,
                                f"±{num_text(sa[0])} against ±{num_text(se[0])} "
                                f"(ratio {sa[0] / se[0]:.3f})", case="adaptive_sp",
                                why="an SP, exact or adaptive, compensates the delay, not d: "
                                    "what remains is the delay-free loop's response to d"))
    for c in cases.values():
        row = _tau_hat_row("fig7_5.tau_hat", c)
        if row is not None:
            rows.append(row)
    for c in cases.values():
        rows.append(_swing_row("fig7_5.swing", c))
    return rows + _peak_rows("fig7_5.peak", cases)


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
        rows.append(Row("fig7_6.status", f"status ({c.name}: {_settings(c)})", claim,
                        _status(c), case=c.name))
    asp, comb = cases.get("adaptive_sp"), cases.get("dob_adaptive_sp")
    exact, dob_exact = cases.get("classical_sp"), cases.get("dob_classical_sp")
    if comb is not None and asp is not None:
        rows.append(_better_row(comb, asp, beh.value))
    if comb is not None:
        rows += _tracking_rows(tf, comb, exact)
        if dob_exact is not None:
            rows.append(Row("fig7_6.adaptive_part", "what the adaptive SP adds to the NMP-DOB: "
                            "combined against DOB + exact classical SP (dob_classical_sp)",
                            NO_COMPARISON, f"combined: {_swing_text(comb)}; with the exact SP: "
                            f"{_swing_text(dob_exact)}", case="dob_adaptive_sp"))
        ch6 = cases.get("dob_adaptive_sp_ch6")
        if ch6 is not None:
            rows.append(Row("fig7_6.ch6_settings", "the combined structure at the ch. 6 "
                            f"estimator settings ({_settings(ch6)})", NO_COMPARISON,
                            f"{_swing_text(ch6)}; at λ = "
                            f"{num_text((_estimator(comb) or ('?',))[0])}: {_swing_text(comb)}",
                            case="dob_adaptive_sp_ch6"))
    for c in cases.values():
        rows.append(_swing_row("fig7_6.swing", c))
    for c in cases.values():
        row = _tau_hat_row("fig7_6.tau_hat", c)
        if row is not None:
            rows.append(row)
    for c in cases.values():
        if c.name.startswith("dob_delayed"):
            placement = _PLACEMENT["dob_delayed"]
        elif c.name.startswith("dob"):
            placement = _PLACEMENT["dob"]
        else:
            continue
        rows.append(Row("fig7_6.placement", f"DOB placement ({c.name})", NO_COMPARISON,
                        placement, case=c.name))
    return rows + _peak_rows("fig7_6.peak", cases)


def _better_row(comb: CaseTrace, asp: CaseTrace, claim: str) -> Row:
    quantity = ("combined (dob_adaptive_sp) against the adaptive SP alone (adaptive_sp), same "
                "estimator settings and horizon")
    unlike = _like_for_like(comb, asp)
    if unlike:
        return Row("fig7_6.better", quantity, f"“{claim}”", f"not compared: {unlike}",
                   verdict=MISSING, case="dob_adaptive_sp",
                   why="the two cases must share estimator settings and horizon to be compared")
    sc, sa, pc, pa = swing(comb), swing(asp), _peak(comb), _peak(asp)
    bounded_c = comb.status != "diverged" and not _growing(comb)
    bounded_a = asp.status != "diverged" and not _growing(asp)
    if bounded_c and not bounded_a:
        better, ours = True, f"combined: {_swing_text(comb)}; alone: grows without bound"
    elif bounded_c and bounded_a and sc and sa and pc and pa:
        better = sc[0] < sa[0] and pc[0] < pa[0]
        ours = (f"swing ±{num_text(sc[0])} against ±{num_text(sa[0])}; peak |y| "
                f"{num_text(pc[0])} against {num_text(pa[0])}")
    else:
        better, ours = False, f"combined: {_swing_text(comb)}; alone: {_swing_text(asp)}"
    return Row("fig7_6.better", quantity, f"“{claim}” (the “better” part)", ours, NO_COMPARISON,
               MATCH if better else DIFFERS, "dob_adaptive_sp",
               criterion=f"bounded where the other grows, or both a smaller swing over the last "
                         f"{num_text(SWING_WINDOW)} s and a smaller peak |y|")


def _tracking_rows(tf: TraceFile, comb: CaseTrace, exact: CaseTrace | None) -> list[Row]:
    beh, abstract = THESIS_VALUES["fig7_6.behaviour"], THESIS_VALUES["abstract.behaviour"]
    sw = swing(comb)
    bounded = comb.status != "diverged" and not _growing(comb)
    # the residual's cause: the DOB's Q bandwidth, predicted from the SP-alone loop's swing
    se = swing(exact) if exact is not None and exact.status != "diverged" else None
    why = q_bandwidth_reason(dob_design(comb), 1.0, se[0] if se else None,
                             without="classical SP alone (classical_sp)",
                             measured=sw[0] if sw else None)
    if why and sw:
        why += (f". The swing's centre, {num_text(sw[1])}, is A(0)/N_P(0) of (5-9) (0.838): the "
                "thesis's SP closes the loop on y_n = P_n·u while the DOB makes the plant act as "
                "Pm = P_n·A/N_P")
    ours = ("grows without bound" if not bounded else
            "tracks" if _tracks(comb) else
            f"bounded, NOT tracking: ±{num_text(sw[0])} around {num_text(sw[1])}" if sw else
            "not recorded")
    rows = [Row("fig7_6.tracking", "tracking of the unit step (dob_adaptive_sp)",
                f"“{beh.value}” (the “tracking” part)", ours, NO_COMPARISON,
                MATCH if _tracks(comb) else DIFFERS, "dob_adaptive_sp",
                criterion=f"|y − 1| ≤ {TRACK_BAND:.0%} of the step over the last "
                          f"{num_text(SWING_WINDOW)} s", why=why)]
    if sw:
        worst = float(np.max(np.abs(comb.signals["y"][comb.t >= comb.t[-1] - SWING_WINDOW]
                                    - 1.0)))
        resembles = bounded and worst <= RESEMBLE_BAND
        rows.append(Row("abstract.resembles", "the combined structure against the nominal "
                        "behaviour (the undisturbed loop settles at the step)",
                        f"“{abstract.value}” (abstract)", f"max |y − 1| = {num_text(worst)} over "
                        f"the last {num_text(SWING_WINDOW)} s", NO_COMPARISON,
                        MATCH if resembles else DIFFERS, "dob_adaptive_sp",
                        criterion=f"“resembles” read as: |y − 1| ≤ {RESEMBLE_BAND:.0%} of the "
                                  f"step over the last {num_text(SWING_WINDOW)} s", why=why))
    return rows


WHY.update({
    "fig7_6.tau_hat": _TAU_WHY,
    "fig7_5.tau_hat": _CH6_TAU_WHY,
    "fig7_6.better": ("the combination does not do better than the adaptive SP alone here: see "
                      "the swing and status rows"),
    "fig7_5.behaviour": "the adaptive SP alone tracks the step here, against the thesis's claim",
})
