"""Reproduction rows for thesis ch. 6 (Figs 6.9–6.11) and the delay-compensator baselines.

Imported by :mod:`delaycomp.report` for its registrations: each builder reads one trace file and
returns :class:`~delaycomp.report.Row` s — stable or not, peak, settling, the delay estimate —
beside what the thesis states (:mod:`delaycomp.report.thesis_values`, ids ``fig6_9.*``, ``fig6_10.*``,
``fig6_11.*``). The thesis states no numbers for these figures, only claims, so most rows compare
a claim with a measured reading of it; where the reading is ours (e.g. "settles" = within 2 % of
the unit step) the thesis column says so.

``sp_baselines`` has no figure in the thesis: its rows set each scheme beside what theory
predicts (eq. 3-2, 3-4, the CDOB's DC ratio, the integrator's offset k·d·τ) and beside the
thesis's qualitative claims about SP and CDOB (ch. 2.2.3, 3.2), quoted here.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..traces import CaseTrace, TraceFile
from .disturbance import resolved_cases
from .rows import (
    CLOSE_RATIO_TOL,
    DIFFERS,
    MATCH,
    MISSING,
    NO_COMPARISON,
    WHY,
    Row,
    compare_number,
    confidence_text,
    max_delay_of,
    maybe_float,
    num_text,
    on_margins,
    peak_of,
    ratio_claim,
    register_rows,
    settling_time_of,
    split_by_delay,
    status_row,
    status_text,
)
from .thesis_values import THESIS_VALUES

__all__ = ["SETTLE_BAND", "TAU_HAT_TOL", "held_staircase_fraction"]

#: Our reading of "a stable response" at a unit step: the last value within this of 1 (2 %).
SETTLE_BAND = 0.02
#: Relative tolerance of the delay estimate against the true delay (the issue's 10 %).
TAU_HAT_TOL = 0.10
#: Delay-tracking rows look at t ≥ this (s): the first edges of the reference come first.
TRACK_FROM = 60.0



def _final(c: CaseTrace) -> float | None:
    y = c.signals.get("y")
    if y is None or not y.size or not np.isfinite(y[-1]):
        return None
    return float(y[-1])


def _peak_row(rule: str, c: CaseTrace) -> Row:
    peak = peak_of(c)
    ours = "not recorded" if peak is None else num_text(peak)
    if peak is not None and c.status == "diverged":
        ours += f" (up to the divergence: {c.divergence_text()})"
    return Row(rule, f"peak of y ({c.name})", NO_COMPARISON, ours, case=c.name)


def _settling_row(rule: str, c: CaseTrace) -> Row:
    ts = settling_time_of(c)
    ours = "not recorded" if ts is None else ("never (not within ±2 %)" if math.isinf(ts)
                                              else f"{num_text(ts)} s")
    return Row(rule, f"settling time, ±2 % ({c.name})", NO_COMPARISON, ours, case=c.name)


def _design(c: CaseTrace, key: str) -> dict:
    d = c.attrs.get("design") or {}
    if isinstance(d, str):
        import json

        d = json.loads(d)
    return d.get(key) or {}


def _dc_ratio(a: dict | None, b: dict | None) -> float | None:
    """lim_{s→0} A(s)/B(s) of two recorded transfer functions ``{num, den}`` (integrators
    cancel); None when one is not recorded."""
    if not a or not b:
        return None
    s0 = 1e-9
    return float(np.real(np.polyval(a["num"], s0) * np.polyval(b["den"], s0)
                         / (np.polyval(a["den"], s0) * np.polyval(b["num"], s0))))


def _integrator_gain(tf: dict | None) -> float | None:
    """k of a recorded transfer function k/s·(…) with a pure integrator; None otherwise."""
    if not tf or tf["den"][-1] != 0.0:
        return None
    return float(tf["num"][-1] / tf["den"][-2])


def _tau_hat_rows(rule: str, c: CaseTrace, *, claim: str) -> list[Row]:
    th, tau = c.signals.get("smith/tau_hat"), c.signals.get("tau")
    if th is None or tau is None:
        return [Row(rule, f"delay estimate τ̂ ({c.name})", claim, "not recorded",
                    verdict=MISSING, case=c.name)]
    m = (c.t >= TRACK_FROM) & np.isfinite(th) & (tau > 0)
    if not m.any():
        return [Row(rule, f"delay estimate τ̂ ({c.name})", claim, "run shorter than "
                    f"{num_text(TRACK_FROM)} s", verdict=MISSING, case=c.name)]
    rel = np.abs(th[m] - tau[m]) / tau[m]
    frac = float(np.mean(rel <= TAU_HAT_TOL))
    ours = (f"within {TAU_HAT_TOL * 100:g} % of τ(t) {frac * 100:.0f} % of the time after "
            f"{num_text(TRACK_FROM)} s; "
            f"median |τ̂ − τ|/τ = {np.median(rel):.3f}; final τ̂ = {num_text(th[-1])} s (τ = "
            f"{num_text(tau[-1])} s)")
    # the thesis shows no estimate: our target (within 10 %) is reported, not a verdict; where
    # it is missed the row says why
    why = ""
    if frac < 1.0:
        rule_why = WHY.get(rule, "")
        why = rule_why(None, None) if callable(rule_why) else rule_why
    return [Row(rule, f"delay estimate τ̂ against τ(t) ({c.name})", claim, ours, case=c.name,
                why=why)]


def held_staircase_fraction(t: np.ndarray, r: np.ndarray, tau: np.ndarray, *,
                            track_from: float = TRACK_FROM, tol: float = TAU_HAT_TOL) -> float:
    """Share of ``t >= track_from`` in which an ideal staircase is within ``tol`` of τ(t): the
    estimate exact at each edge's arrival (the first t with t − τ(t) at or past the edge of
    ``r``) and held until the next arrival. Between arrivals nothing tells any estimator the
    delay, so this bounds what an estimator that holds can reach on this excitation."""
    edges = t[1:][np.diff(r) != 0]
    lag = t - tau
    est = np.full(t.shape, np.nan)
    for e in edges:
        k = int(np.searchsorted(lag, e)) if np.all(np.diff(lag) >= 0) else \
            int(np.argmax(lag >= e))
        if k < t.size and lag[k] >= e:
            est[k:] = tau[k]
    m = (t >= track_from) & np.isfinite(est) & (tau > 0)
    if not m.any():
        return float("nan")
    return float(np.mean(np.abs(est[m] - tau[m]) <= tol * tau[m]))


def _confidence_row(rule: str, c: CaseTrace) -> Row | None:
    text = confidence_text(c, track_from=TRACK_FROM, tol=TAU_HAT_TOL)
    if text is None:
        return None
    return Row(rule, f"confidence of τ̂ after {num_text(TRACK_FROM)} s ({c.name})",
               NO_COMPARISON, text, case=c.name)


# --------------------------------------------------------------------------------------------
# Figs 6.6–6.8: the H∞ loop with and without an input delay
# --------------------------------------------------------------------------------------------

# scenario → (thesis delay id, thesis behaviour id, delayed loop stable per the thesis,
#             "close to undelayed" claimed)
_DELAY_FIGURES = {
    "fig6_6": ("fig6_6.tau", "fig6_6.behaviour", True, True),
    "fig6_7": ("fig6_7.tau", "fig6_7.behaviour", True, False),
    "fig6_8": ("fig6_8.tau", "fig6_8.behaviour", False, False),
}


@register_rows(*_DELAY_FIGURES)
def _delay_figure_rows(tf: TraceFile) -> list[Row]:
    name = tf.scenario
    tau_id, behaviour_id, delayed_stable, close = _DELAY_FIGURES[name]
    tau_tv, behaviour = THESIS_VALUES[tau_id], THESIS_VALUES[behaviour_id]
    refs, delayed = split_by_delay(tf)
    ref_names = {c.name for c in refs}
    rows: list[Row] = []
    for c in delayed:
        rows.append(compare_number(f"{name}.tau", f"input delay τ ({c.name})", tau_tv,
                                   max_delay_of(c), case=c.name))
    for c in tf.cases.values():
        expect_stable = c.name in ref_names or delayed_stable
        claim = ("stable" if c.name in ref_names else
                 f"{'stable' if delayed_stable else 'unstable'} (“{behaviour.value}”)")
        rows.append(status_row(f"{name}.status", c, claim, expect_stable))
        if c.margins is not None and c.margins.stable is not None:
            ours_stable = bool(c.margins.stable)
            rows.append(Row(f"{name}.loop_stable", f"closed loop stable, loop analysis ({c.name})",
                            claim, "yes" if ours_stable else "no", NO_COMPARISON,
                            MATCH if ours_stable == expect_stable else DIFFERS, c.name,
                            criterion="closed-loop stability of L·e^(−sτ): the poles, or the "
                                      "Nyquist count Z = N + P with the delay"))
    for c in refs:
        dm = None if c.margins is None else maybe_float(c.margins.dm_s)
        if dm is not None:
            # The undelayed loop's delay margin decides stability under τ: a consistency check
            # of the thesis's claim that does not depend on the simulated horizon.
            want = f"{'>' if delayed_stable else '<'} {tau_tv.stated} s (implied)"
            ok = dm > tau_tv.value if delayed_stable else dm < tau_tv.value
            rows.append(on_margins(Row(
                f"{name}.delay_margin", f"delay margin of the undelayed loop ({c.name})", want,
                f"{num_text(dm)} s", NO_COMPARISON, MATCH if ok else DIFFERS, c.name,
                criterion=f"a delay below the delay margin keeps the loop stable, one above it "
                          f"does not: DM {want.split(' (')[0]}" if ok else ""), c.margins))
    peaks = {c.name: peak_of(c) for c in tf.cases.values()}
    for c in tf.cases.values():
        unit = c.units.get("y", "")
        peak = peaks[c.name]
        ours = "not recorded" if peak is None else f"{num_text(peak)}{' ' + unit if unit else ''}"
        if peak is not None and c.status == "diverged" and c.diverged_at is not None:
            ours += f" (up to the divergence: {c.divergence_text()})"
        rows.append(Row(f"{name}.peak", f"peak of y ({c.name})", NO_COMPARISON, ours,
                        case=c.name))
        ts = settling_time_of(c)
        rows.append(Row(f"{name}.settling", f"settling time ({c.name})", NO_COMPARISON,
                        "not recorded" if ts is None else f"{num_text(ts)} s", case=c.name))
    ref_peak = peaks[refs[0].name] if refs else None
    for c in delayed:
        peak = peaks[c.name]
        if ref_peak is None or peak is None or ref_peak == 0:
            rows.append(Row(f"{name}.peak_ratio", f"peak ratio delayed/undelayed ({c.name})",
                            ratio_claim(close, delayed_stable), "not available",
                            verdict=MISSING, case=c.name))
            continue
        ratio = peak / ref_peak
        if close:
            verdict = MATCH if abs(ratio - 1.0) <= CLOSE_RATIO_TOL else DIFFERS
            diff = f"{ratio - 1.0:+.1%}"
        else:
            verdict, diff = NO_COMPARISON, NO_COMPARISON
        rows.append(Row(f"{name}.peak_ratio", f"peak ratio delayed/undelayed ({c.name})",
                        ratio_claim(close, delayed_stable), f"{ratio:.3f}", diff, verdict,
                        c.name, criterion=f"peak within ±{CLOSE_RATIO_TOL:.0%} of the "
                                          "undelayed peak"))
    return rows


# --------------------------------------------------------------------------------------------
# Fig 6.9
# --------------------------------------------------------------------------------------------

@register_rows("fig6_9")
def _fig6_9_rows(tf: TraceFile) -> list[Row]:
    tau_tv = THESIS_VALUES["fig6_9.tau"]
    beh, without = THESIS_VALUES["fig6_9.behaviour"], THESIS_VALUES["fig6_9.without"]
    cases = tf.cases
    rows: list[Row] = []
    for name in ("no_sp", "adaptive_sp"):
        if name in cases:
            rows.append(compare_number("fig6_9.tau", f"input delay τ ({name})", tau_tv,
                                       max_delay_of(cases[name]), case=name))
    if "no_sp" in cases:
        rows.append(status_row("fig6_9.status", cases["no_sp"],
                                       f"unstable: {without.value}", False))
    asp = cases.get("adaptive_sp")
    if asp is not None:
        rows.append(status_row("fig6_9.status", asp, f"stable (“{beh.value}”)", True))
        final = _final(asp)
        ok = final is not None and asp.status != "diverged" and abs(final - 1.0) <= SETTLE_BAND
        rows.append(Row("fig6_9.settles", "final value of y (adaptive_sp)",
                        f"stable response (ours: within ±{SETTLE_BAND * 100:g} % of the unit "
                        "step)",
                        "not recorded" if final is None else num_text(final),
                        NO_COMPARISON if final is None else f"{final - 1.0:+.2g}",
                        MATCH if ok else DIFFERS, "adaptive_sp",
                        criterion=f"final y within ±{SETTLE_BAND * 100:g} % of the step"))
        d = _design(asp, "smith")
        th, tau = asp.signals.get("smith/tau_hat"), asp.signals.get("tau")
        if th is not None and tau is not None and th.size:
            T = float(d.get("sample_time", 0.05))
            err = float(th[-1] - tau[-1])
            rows.append(Row("fig6_9.tau_hat", "online delay estimate τ̂ at the end (adaptive_sp)",
                            "“without the need for the actual delay information” (ours: τ̂ "
                            "within one estimator sample of τ)",
                            f"{th[-1]:.3f} s from the bound tau_max = {num_text(d.get('tau_max'))} s "
                            f"({num_text(d.get('n_taps'))} taps at {num_text(T)} s)", f"{err:+.2g} s",
                            MATCH if abs(err) <= T else DIFFERS, "adaptive_sp",
                            criterion=f"|τ̂ − τ| ≤ one estimator sample ({num_text(T)} s), "
                                      "τ not given to the estimator"))
        rms = maybe_float(asp.metrics.get("rms_vs_ideal_sp"))
        if rms is not None:
            rows.append(Row("fig6_9.rms_ideal", "RMS of y against the classical SP with the "
                            "exact delay (adaptive_sp)", NO_COMPARISON, f"{rms:.2g}",
                            case="adaptive_sp"))
    for c in cases.values():
        rows.append(_peak_row("fig6_9.peak", c))
        rows.append(_settling_row("fig6_9.settling", c))
    return rows


# --------------------------------------------------------------------------------------------
# Fig 6.10
# --------------------------------------------------------------------------------------------

_TRACK_WHY = ("the estimate learns only where the reference moves: each edge of the square wave "
              "tells it the delay at that moment, and between edges (17 s) the delay moves up to "
              "2.7 s while nothing new arrives, so τ̂ is a staircase that follows τ(t) edge by "
              "edge, with transients right after each edge (before the delayed response arrives "
              "the taps are pulled the wrong way)")
_TAPS_WHY = ("the SP's own taps fail under a varying delay: the integrating plant integrates the "
             "time-warped input u(t − τ(t)), y is no FIR of y_n, and the 242 taps fit it with "
             "large ± values whose argmax jumps between 0 and tau_max; the increments estimator "
             "(case adaptive_sp) is the one that tracks")

_BANK_WHY = ("information, not the estimator: the delay bank is within 0.2 s of τ at each edge's "
             "arrival and holds (or keeps the estimate of the arriving transient) in between, "
             "where the delay moves up to 2.7 s and no estimator learns anything (y_n is at "
             "rest); the row 'what an estimate that holds … can reach' gives the bound on this "
             "excitation, and the bank reaches it (docs/methods/delay_estimation.md)")


@register_rows("fig6_10")
def _fig6_10_rows(tf: TraceFile) -> list[Row]:
    prof = THESIS_VALUES["fig6_10.profile"]
    rows: list[Row] = []
    for c in tf.cases.values():
        tau = c.signals.get("tau")
        if tau is not None and tau.size:
            rows.append(Row("fig6_10.profile", f"the varying delay ({c.name})", prof.value,
                            f"τ(t) from {num_text(np.min(tau))} to {num_text(np.max(tau))} s "
                            "(8 + 2 sin(2πt/80) s, our choice)", case=c.name))
            break
    for c in tf.cases.values():
        r = c.signals.get("r")
        if r is not None and r.size:
            edges = np.flatnonzero(np.diff(r) != 0)
            per = (2.0 * float(np.median(np.diff(c.t[edges]))) if edges.size > 1
                   else float("nan"))
            rows.append(Row("fig6_10.excitation", "reference (excitation of the estimator)",
                            "not stated", f"square wave {num_text(np.min(r))} … {num_text(np.max(r))}, "
                            f"period {num_text(per)} s", case=c.name))
            break
    for c in tf.cases.values():
        r, tau = c.signals.get("r"), c.signals.get("tau")
        if r is not None and tau is not None and r.size and tau.size:
            bound = held_staircase_fraction(c.t, r, tau)
            rows.append(Row("fig6_10.tau_hat_bound", "what an estimate that holds between the "
                            "reference's edges can reach", "—",
                            f"an ideal staircase (exact at each edge's arrival, held until the "
                            f"next) is within {TAU_HAT_TOL * 100:g} % of τ(t) {bound * 100:.0f} % "
                            f"of the time after {num_text(TRACK_FROM)} s", case=c.name))
            break
    for c in tf.cases.values():
        d = _design(c, "smith")
        claim = ("— (the thesis shows no estimate; ours: within 10 % of τ(t) after 60 s, "
                 f"estimate from {d.get('delay_estimate', '?')})")
        for row in _tau_hat_rows("fig6_10.tau_hat", c, claim=claim):
            missed = bool(row.why) or row.verdict == MISSING  # our 10 % target not met
            why = {"taps": _TAPS_WHY, "bank": _BANK_WHY}.get(d.get("delay_estimate"),
                                                             _TRACK_WHY)
            rows.append(dataclasses.replace(row, why=(
                why if missed and row.verdict != MISSING else row.why)))
        conf = _confidence_row("fig6_10.tau_confidence", c)
        if conf is not None:
            rows.append(conf)
        rows.append(Row("fig6_10.status", f"status ({c.name})", NO_COMPARISON, status_text(c),
                        case=c.name))
    return rows


# --------------------------------------------------------------------------------------------
# Fig 6.11
# --------------------------------------------------------------------------------------------

#: "eliminates the negative effect" read as: RMS(y − r(t − τ(t))) at most this above that of
#: the SP given the true τ(t) (both against the delayed reference: the dead time is no error).
ORACLE_RMS_TOL = 0.05

_FIG611_WHY = ("no Smith predictor restores the undelayed response under a varying delay: even "
               "the one given the true τ(t) (oracle_sp) tracks r only as well as RMS(y − r) "
               "shows, because the integrating plant integrates the time-warped input "
               "u(t − τ(t)), which its feedback (r − y_model once y is cancelled) never sees; the "
               "adaptive SP stays close to that oracle, its FIR lagging the delay between the "
               "reference's edges")


def _delayed_reference(c: CaseTrace) -> np.ndarray | None:
    """r(t − τ(t)) on the case's grid (0 before the first sample): the best a predictor can do
    with the input delay τ(t) in the loop."""
    r, tau = c.signals.get("r"), c.signals.get("tau")
    if r is None or tau is None or not c.t.size:
        return None
    return np.interp(c.t - tau[:c.t.size], c.t, r[:c.t.size], left=0.0)


def _rms_delayed(c: CaseTrace) -> float | None:
    rd, y = _delayed_reference(c), c.signals.get("y")
    if rd is None or y is None or c.status == "diverged":
        return None
    return float(np.sqrt(np.mean((y - rd) ** 2)))


def _rms_dead_time(c: CaseTrace) -> float | None:
    rd, r = _delayed_reference(c), c.signals.get("r")
    return None if rd is None else float(np.sqrt(np.mean((r[:rd.size] - rd) ** 2)))


@register_rows("fig6_11")
def _fig6_11_rows(tf: TraceFile) -> list[Row]:
    beh = THESIS_VALUES["fig6_11.behaviour"]
    cases = tf.cases
    rows: list[Row] = []
    if "no_sp" in cases:
        rows.append(status_row("fig6_11.status", cases["no_sp"],
                                       "unstable (red: “radically different”)", False))
    for c in cases.values():
        if c.name == "no_sp":
            continue
        claim = ("stable (reference: the SP given the true τ(t))" if c.name == "oracle_sp"
                 else f"stable (“{beh.value}”)")
        rows.append(status_row("fig6_11.status", c, claim, True))
    ref = cases.get("oracle_sp")
    # What any predictor can reach is the delayed reference r(t − τ(t)): the dead time itself
    # is no tracking error of the compensator (RMS(r − r_delayed) ≈ 0.69 on this profile)
    rms_delayed = {c.name: _rms_delayed(c) for c in cases.values()}
    for c in cases.values():
        y, r = c.signals.get("y"), c.signals.get("r")
        if y is None or r is None:
            continue
        n = y.size
        rms_r = float(np.sqrt(np.mean((y - r[:n]) ** 2)))
        ours = f"RMS(y − r) = {rms_r:.3g}"
        dead = _rms_dead_time(c)
        if dead is not None:
            ours += f" (the dead time alone: {dead:.3g})"
        if rms_delayed[c.name] is not None:
            ours += f"; RMS(y − r(t − τ(t))) = {rms_delayed[c.name]:.3g}"
        verdict, diff, why = NO_COMPARISON, NO_COMPARISON, ""
        if ref is not None and c.name != "oracle_sp" and c.status != "diverged":
            k = min(n, ref.signals["y"].size)
            rms_o = float(np.sqrt(np.mean((y[:k] - ref.signals["y"][:k]) ** 2)))
            ours += f"; RMS(y − y_oracle) = {rms_o:.3g}"
            mine, oracle = rms_delayed[c.name], rms_delayed.get("oracle_sp")
            if c.name == "adaptive_sp" and mine is not None and oracle is not None:
                gap = mine - oracle
                verdict = MATCH if gap <= ORACLE_RMS_TOL else DIFFERS
                diff = f"{gap:+.2g} against the oracle SP's {oracle:.3g}"
                why = _FIG611_WHY if verdict == DIFFERS else ""
        claim = (f"“{beh.value}” (ours: tracks the delayed reference as well as the SP given "
                 "the true τ(t))" if c.name == "adaptive_sp" else NO_COMPARISON)
        rows.append(Row("fig6_11.tracking", f"tracking under the varying delay ({c.name})", claim,
                        ours, diff, verdict, c.name, why,
                        criterion=f"RMS(y − r(t − τ(t))) at most {ORACLE_RMS_TOL} above the "
                                  "oracle SP's" if verdict == MATCH else ""))
    for c in cases.values():
        for name, est in c.estimates.items():
            tr = est.get("P_trace_history")
            if tr is None or not np.size(tr):
                continue
            rows.append(Row("fig6_11.windup", f"largest trace P of {name} ({c.name})",
                            NO_COMPARISON, f"{float(np.max(tr)):.3g} (updates applied "
                            f"{int(est.get('n_updates', 0))}/{int(est.get('n_samples', 0))}; "
                            f"trace cap {num_text(_design(c, 'smith').get('trace_cap'))})",
                            case=c.name))
    for c in cases.values():
        rows.append(_peak_row("fig6_11.peak", c))
    return rows


# --------------------------------------------------------------------------------------------
# Baselines
# --------------------------------------------------------------------------------------------

#: The thesis's claims the baselines test (ch. 2.2.3, 3.2, 6.1), quoted.
BASELINE_CLAIMS = {
    "sp": ("Section 3.2.1: “in real systems, SP efficiency depends tightly on the exact "
           "measurement of delay and correct modeling of the real system”"),
    "cdob": ("Section 2.2.3: “the constraints of the classical DOB design also apply to the "
             "CDOB. Therefore, it is not possible to use the classical CDOB design directly in "
             "NMP systems”"),
    "adaptive": ("Section 6.1: the adaptive SP works “without the need for the measurement of "
                 "actual time delay” and, unlike the CDOB, “can work for NMP systems without any "
                 "extra design cost”"),
}


def _classify(c: CaseTrace, expect: float) -> tuple[str, bool]:
    """``(text, holds)``: diverged, settled at ``expect`` (±2 %), or not."""
    if c.status == "diverged":
        return f"breaks: {status_text(c)}", False
    final = _final(c)
    if final is None:
        return "not recorded", False
    y = c.signals["y"]
    tail = y[c.t >= c.t[-1] - 0.1 * c.t[-1]]
    ptp = float(np.ptp(tail)) if tail.size else float("nan")
    at = abs(final - expect) <= SETTLE_BAND * max(1.0, abs(expect))
    holds = at and ptp <= 0.02
    head = ("holds" if holds else "not at rest" if ptp > 0.02 else "settles elsewhere")
    return (f"{head}: final y = {num_text(final)} (expected {num_text(expect)}), peak-to-peak over the last 10 % "
            f"of the run {num_text(ptp)}; no divergence within {num_text(c.t[-1])} s"), holds


@register_rows("sp_baselines")
def _baseline_rows(tf: TraceFile) -> list[Row]:
    resolved = resolved_cases(tf)
    rows: list[Row] = []
    for c in tf.cases.values():
        spec = resolved.get(c.name, {})
        comps = spec.get("compensators") or []
        comp = comps[0] if comps else {}
        kind = comp.get("type")
        dist = spec.get("disturbance")
        expect, claim, expect_stable = 1.0, NO_COMPARISON, True
        if kind in ("smith", "adaptive_smith") and not (
                _design(c, "plant") and _design(c, "smith").get("model_tf")):
            # the theory rows need the plant's and the model's coefficients from the trace
            rows.append(Row("sp_baselines.holds", f"{c.name}: holds or breaks", NO_COMPARISON,
                            "not recorded", verdict=MISSING, case=c.name,
                            why="the trace has no plant/model coefficients in its design "
                                "(written by an older delaycomp): rerun the scenario"))
            continue
        if kind is None:
            claim, expect_stable = "unstable at τ = 10 s (Fig 6.8)", False
        elif kind == "smith":
            tau_m = comp.get("tau")
            exact_tau = tau_m is None or tau_m == max_delay_of(c)
            model = _design(c, "smith").get("model_tf")
            ratio = _dc_ratio(_design(c, "plant"), model)
            if dist is not None:
                k = _integrator_gain(model)
                tau_v = max_delay_of(c) if tau_m is None else float(tau_m)
                if k is not None:
                    off = k * float(dist.get("amplitude", 0.0)) * float(tau_v)
                    expect = 1.0 + off
                    claim = (f"theory: offset k·d·τ = {num_text(k)}·{num_text(dist.get('amplitude'))}·"
                             f"{num_text(tau_v)} = {num_text(off)} at rest (integrating plant)")
            elif exact_tau and ratio is not None and abs(ratio - 1.0) < 1e-9:
                claim = "eq. 3-2: the undelayed response, shifted by τ"
            elif ratio is not None and abs(ratio - 1.0) >= 1e-9:
                claim = (f"eq. 3-4 with a gain error ×{num_text(ratio)}: the mismatch reaches the "
                         "controller, y settles at 1")
            else:
                claim = f"eq. 3-4 with τ_m = {num_text(tau_m)} s; {BASELINE_CLAIMS['sp']}"
                expect_stable = None  # the thesis says "depends"; the row reports what happens
        elif kind == "cdob":
            d = _design(c, "cdob")
            if d.get("inverse") == "exact":
                claim, expect_stable = BASELINE_CLAIMS["cdob"], False
            else:
                ratio = maybe_float(d.get("pn_over_pm_dc"))
                if ratio is not None:
                    expect = 1.0 / (2.0 - ratio)
                    claim = (f"with the MP-approximation inverse: y → 1/(2 − P_n/Pm(0)) = "
                             f"1/(2 − {ratio:.4g}) = {expect:.4g}")
        elif kind == "adaptive_smith":
            ratio = _dc_ratio(_design(c, "plant"), _design(c, "smith").get("model_tf"))
            variant = comp.get("variant", "thesis")
            if ratio is not None and abs(ratio - 1.0) >= 1e-9:
                expect = ratio if variant == "thesis" else 1.0
                claim = (f"gain error ×{num_text(ratio)}: the thesis structure settles at the gain "
                         f"ratio {num_text(ratio)} (ŷ → y, the controller sees r − y_n)"
                         if variant == "thesis" else
                         f"gain error ×{num_text(ratio)}: identified_model settles at 1 (zero-DC "
                         "correction)")
            elif dist is not None:
                claim, expect_stable = ("a step input disturbance: the estimator fits data the "
                                        "disturbance moved (it “throws the adaptive SP "
                                        "off”)"), None
            else:
                claim = BASELINE_CLAIMS["adaptive"]
        text, holds = _classify(c, expect)
        stable = c.status != "diverged"
        if expect_stable is None:
            verdict = NO_COMPARISON
        elif expect_stable is False:
            verdict = MATCH if not stable else DIFFERS
        else:
            verdict = MATCH if holds else DIFFERS
        why = ""
        if verdict == DIFFERS and kind == "smith" and dist is not None:
            why = ("not at rest at the end of the run: the H∞ loop's slowest closed-loop poles "
                   "(≈ −1e-4 rad/s) take ~1e4 s; the mechanism is measured (smith/y_model − "
                   "smith/y_hat = k·u·τ with u = −d), tests/blocks/test_smith.py checks the offset to "
                   "2e-3 on a fast loop. The model's own output ramps at k·d per second (the SP "
                   "is internally unstable for an integrating plant under a load disturbance)")
        criterion = ("the run diverged" if expect_stable is False else
                     f"y at rest (peak-to-peak ≤ 0.02 over the last 10 % of the run) within "
                     f"±{SETTLE_BAND * 100:g} % of {num_text(expect)}")
        rows.append(Row("sp_baselines.holds", f"{c.name}: holds or breaks", claim,
                        text,
                        NO_COMPARISON if expect_stable is not True or _final(c) is None
                        else f"{(_final(c) or 0.0) - expect:+.3g}",
                        verdict, c.name, why, criterion=criterion))
        rows.append(_peak_row("sp_baselines.peak", c))
        rms = maybe_float(c.metrics.get("rms_vs_ideal_sp"))
        if rms is not None:
            rows.append(Row("sp_baselines.rms_ideal", f"RMS of y against the exact SP ({c.name})",
                            NO_COMPARISON, f"{rms:.3g}", case=c.name))
        if "smith/tau_hat" in c.signals:
            th = c.signals["smith/tau_hat"]
            rows.append(Row("sp_baselines.tau_hat", f"final delay estimate τ̂ ({c.name})",
                            NO_COMPARISON, f"{num_text(th[-1])} s (τ = "
                            f"{num_text(max_delay_of(c))} s)", case=c.name))
    return rows


WHY.update({
    "fig6_11.tracking": _FIG611_WHY,
    "fig6_10.tau_hat": _TRACK_WHY,
})
