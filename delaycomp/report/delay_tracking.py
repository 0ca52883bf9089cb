"""Reproduction rows of the delay-tracking studies of issue 13 (beyond the thesis).

``delay_steps``: a first-order-plus-dead-time plant whose input delay steps between 10 and 30 s;
per step, the share of the time after a settling window in which each estimate τ̂ is within
10 % of τ(t). ``delay_estimation_mc_sweep``: the RMS error of τ̂ over random plants, delays and
noise levels, per estimator. Method: docs/methods/delay_estimation.md
"""

from __future__ import annotations

import numpy as np

from ..traces import CaseTrace, TraceFile
from .rows import NO_COMPARISON, Row, confidence_text, num_text, register_rows, status_text

__all__ = ["MC_FROM", "SETTLING_WINDOW", "TRACK_TARGET", "mc_errors", "step_fractions"]

#: After a delay step, τ̂ is judged from this long after the step on (s): the next edge of the
#: reference comes within 20 s, its response arrives τ ≤ 30 s later (configs/delay_steps.yaml).
SETTLING_WINDOW = 60.0
#: The issue's target: within 10 % of τ(t) for at least this share of the judged time.
TRACK_TARGET = 0.90
#: Relative tolerance of τ̂ against τ(t).
_TOL = 0.10
#: The RLSWVF rows look at t ≥ this (s), as the fig 6.10 rows.
_TRACK_FROM = 60.0


def step_fractions(t: np.ndarray, tau: np.ndarray, tau_hat: np.ndarray, *,
                   window: float = SETTLING_WINDOW,
                   tol: float = _TOL) -> list[tuple[float, float, float]]:
    """Per constant stretch of τ(t) (from t = 0 and after each step): ``(t_step, τ, share)``,
    the share of ``t_step + window ≤ t < next step`` with ``|τ̂ − τ| ≤ tol·τ`` (NaN when that
    interval is empty)."""
    starts = np.concatenate([[0], np.flatnonzero(np.diff(tau) != 0) + 1])
    ends = np.concatenate([starts[1:], [t.size]])
    out = []
    for a, b in zip(starts, ends, strict=True):
        m = np.zeros(t.size, bool)
        m[a:b] = t[a:b] >= t[a] + window
        m &= np.isfinite(tau_hat)
        share = (float(np.mean(np.abs(tau_hat[m] - tau[m]) <= tol * tau[m])) if m.any()
                 else float("nan"))
        out.append((float(t[a]), float(tau[a]), share))
    return out


def _estimate_rows(c: CaseTrace) -> list[Row]:
    th, tau = c.signals.get("smith/tau_hat"), c.signals.get("tau")
    if th is None or tau is None:
        return []
    parts = step_fractions(c.t, tau, th)
    judged = [s for _, _, s in parts if np.isfinite(s)]
    per_step = "; ".join(f"from {num_text(t0)} s (τ = {num_text(v)} s): "
                         + ("—" if not np.isfinite(s) else f"{s * 100:.0f} %")
                         for t0, v, s in parts)
    # the judged time of all stretches together
    m = np.zeros(c.t.size, bool)
    starts = np.concatenate([[0], np.flatnonzero(np.diff(tau) != 0) + 1])
    for a, b in zip(starts, np.concatenate([starts[1:], [c.t.size]]), strict=True):
        m[a:b] = c.t[a:b] >= c.t[a] + SETTLING_WINDOW
    overall = float(np.mean(np.abs(th[m] - tau[m]) <= _TOL * tau[m])) if m.any() else np.nan
    met = sum(s >= TRACK_TARGET for s in judged)
    rows = [Row("delay_steps.tau_hat", f"τ̂ within 10 % of τ after each step's {num_text(SETTLING_WINDOW)} s "
                f"window ({c.name})", f"— (ours: ≥ {TRACK_TARGET * 100:g} % after each step)",
                f"{overall * 100:.1f} % of the judged time; target met after {met} of "
                f"{len(judged)} steps; {per_step}", case=c.name),
            Row("delay_steps.rms", f"RMS(τ̂ − τ) over the judged time ({c.name})", NO_COMPARISON,
                f"{float(np.sqrt(np.mean((th[m] - tau[m]) ** 2))):.3g} s", case=c.name)]
    text = confidence_text(c, track_from=0.0, tol=_TOL)
    if text is not None:
        rows.append(Row("delay_steps.confidence", f"confidence of τ̂, whole run ({c.name})",
                        NO_COMPARISON, text, case=c.name))
    return rows


@register_rows("delay_steps")
def _delay_steps_rows(tf: TraceFile) -> list[Row]:
    rows: list[Row] = []
    for c in tf.cases.values():
        tau = c.signals.get("tau")
        if tau is not None and tau.size:
            steps = np.flatnonzero(np.diff(tau) != 0) + 1
            rows.append(Row("delay_steps.profile", "the delay", NO_COMPARISON,
                            f"{steps.size} steps at t = "
                            + ", ".join(num_text(c.t[k]) for k in steps)
                            + f" s, values {num_text(np.min(tau))} … {num_text(np.max(tau))} s; "
                            f"settling window {num_text(SETTLING_WINDOW)} s", case=c.name))
            break
    for c in tf.cases.values():
        rows.extend(_estimate_rows(c))
        rows.append(Row("delay_steps.status", f"status ({c.name})", NO_COMPARISON,
                        status_text(c), case=c.name))
    return rows


@register_rows("rlswvf")
def _rlswvf_rows(tf: TraceFile) -> list[Row]:
    ref = tf.cases.get("oracle_sp")
    rows: list[Row] = []
    for c in tf.cases.values():
        m = c.t >= _TRACK_FROM
        parts = []
        y, r, tau = (c.signals.get(k) for k in ("y", "r", "tau"))
        if y is not None and r is not None and tau is not None and m.any():
            # against the delayed reference r(t − τ(t)): the dead time is no error
            r_d = np.interp(c.t - tau, c.t, r, left=0.0)
            parts.append(f"RMS(y − r(t − τ(t))) = {np.sqrt(np.mean((y[m] - r_d[m]) ** 2)):.4f}")
        th = c.signals.get("smith/tau_hat")
        if th is not None and tau is not None and m.any():
            ok = np.abs(th[m] - tau[m]) <= _TOL * tau[m]
            parts.append(f"τ̂ within 10 % {np.mean(ok) * 100:.0f} % of the time")
        for key, what in (("smith/forgetting", "λ of the SP's FIR"),
                          ("smith/forgetting_delay", "λ of the increments estimator")):
            lam = c.signals.get(key)
            if lam is not None and m.any():
                parts.append(f"{what}: min {np.min(lam[m]):.3f}, median {np.median(lam[m]):.4f}"
                             f", at the clamp {np.mean(lam[m] <= np.min(lam[m])) * 100:.0f} %")
        if parts:
            rows.append(Row("rlswvf.case", f"after {num_text(_TRACK_FROM)} s ({c.name})",
                            NO_COMPARISON, "; ".join(parts), case=c.name))
        rows.append(Row("rlswvf.status", f"status ({c.name})", NO_COMPARISON, status_text(c),
                        case=c.name))
    if ref is None:
        rows.append(Row("rlswvf.case", "the oracle SP", NO_COMPARISON, "not in the trace file"))
    return rows


#: Monte Carlo rows judge τ̂ from this time on (s): the first edges of the reference first.
MC_FROM = 100.0


def mc_errors(t: np.ndarray, tau_hat: np.ndarray, tau: np.ndarray, *,
              t_from: float = MC_FROM) -> tuple[np.ndarray, np.ndarray]:
    """Per sample (rows of ``tau_hat``, constant delays ``tau``): the RMS of τ̂ − τ over
    ``t >= t_from`` and the share of that time within 10 % of τ."""
    m = t >= t_from
    err = tau_hat[:, m] - tau[:, None]
    rms = np.sqrt(np.mean(err ** 2, axis=1))
    share = np.mean(np.abs(err) <= _TOL * tau[:, None], axis=1)
    return rms, share


@register_rows("delay_estimation_mc_sweep")
def _mc_rows(tf: TraceFile) -> list[Row]:
    from ..traces import read_sweep

    data = read_sweep(tf.path)
    tau = data.parameters.get("delay.tau")
    rows: list[Row] = []
    if tau is None:
        return [Row("delay_mc.rms", "RMS(τ̂ − τ)", NO_COMPARISON,
                    "no delay.tau among the swept parameters")]
    p = data.parameters
    drawn = ", ".join(f"{k} {num_text(float(np.min(v)))} … {num_text(float(np.max(v)))}"
                      for k, v in p.items() if k != "noise.seed")
    rows.append(Row("delay_mc.samples", "samples", NO_COMPARISON,
                    f"{data.n} random plants, delays and noise levels ({drawn}); τ̂ judged over "
                    f"t ≥ {num_text(MC_FROM)} s"))
    for name, cd in data.cases.items():
        th = cd.signals.get("smith/tau_hat")
        if th is None or cd.t is None:
            rows.append(Row("delay_mc.rms", f"RMS(τ̂ − τ) ({name})", NO_COMPARISON,
                            "not recorded", case=name))
            continue
        ok = (cd.status == "ok") & np.all(np.isfinite(th), axis=1)
        rms, share = mc_errors(cd.t, th[ok], tau[ok])
        rows.append(Row(
            "delay_mc.rms", f"RMS(τ̂ − τ) over the samples ({name})", NO_COMPARISON,
            f"{np.sqrt(np.mean(rms ** 2)):.3g} s over {int(ok.sum())} of {data.n} samples "
            f"(per sample: median {np.median(rms):.3g} s, 90th percentile "
            f"{np.percentile(rms, 90):.3g} s); within 10 % of τ for ≥ 90 % of the time in "
            f"{np.mean(share >= TRACK_TARGET) * 100:.0f} % of the samples", case=name))
        big = p.get("noise.amplitude")
        if big is not None:
            hi = big[ok] >= np.median(big)
            rows.append(Row(
                "delay_mc.noise", f"RMS(τ̂ − τ) by noise level ({name})", NO_COMPARISON,
                f"noise below the median amplitude: {np.sqrt(np.mean(rms[~hi] ** 2)):.3g} s; "
                f"above: {np.sqrt(np.mean(rms[hi] ** 2)):.3g} s", case=name))
    return rows
