"""Reproduction rows for thesis ch. 5: the H∞ loop (fig 5.3) and the NMP disturbance observer
(figs 5.4, 5.5, 5.7–5.11).

Every *ours* value is read from the trace file (the DOB stores its design under the case's
``attrs_json["design"]["dob"]`` and its loops under ``loops/``); the thesis values come from
:mod:`delaycomp.report.thesis_values`. Importing this module registers the rows.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..traces import TraceFile
from .rows import (
    DIFFERS,
    MATCH,
    MISSING,
    NO_COMPARISON,
    WHY,
    Row,
    compare_number,
    margin_text,
    maybe_float,
    num_text,
    register_rows,
)
from .thesis_values import THESIS_VALUES

__all__: list[str] = []

_FIG5_3_WHY = ("the thesis's W_T has a pole at +0.001 which no controller stabilises; we use "
               "s²/(5(s+0.001)). γ_opt = 1.00554 is degenerate (GM 43.3 dB at the optimum, the "
               "controller is not unique) and the thesis does not give its γ; backed off 0.13 % "
               "we get the thesis's margins to 0.11 dB / 0.16°, and a 5e-4 relative change of γ "
               "moves GM by ≈ 1.3 dB, so the last digit cannot be pinned without the thesis's γ")

WHY.update({
    "fig5_3.gm": _FIG5_3_WHY,
    "fig5_3.pm": _FIG5_3_WHY,
    "fig5_5.cost": ("the thesis's cost (2-17/5-7) is ambiguous and degenerate: every reading has "
                    "an optimum with the s² and s coefficients → 0 (causal); under the reading we "
                    "default to (|e|² + wrapped phase difference², x_amp = exp(−10ω), x_phase = "
                    "10, mean over 200 points on [0, 12.449] rad/s) (5-9) is not the optimum; "
                    "ours keeps |n₂| ≥ 0.1 and numerator damping ≥ 0.75 to stay non-causal"),
    "fig5_5.dc": ("(5-9) has A(0) = −72.63/6.963 = −10.43 against N_P(0) = −12.45: a 16 % DC "
                  "error the thesis does not mention"),
    "fig5_7.pm": ("with the nominal model as the plant the inner loop is Q/(1 − Q); for the "
                  "thesis's PM 90° that is 1/(τs), i.e. a first-order Q, but Pm from (5-9) has "
                  "relative degree 2, so Q·Pm⁻¹ needs Q of order ≥ 2, and Q = 1/(τs + 1)² gives "
                  "1/(τs(τs + 2)): PM 76.3° for every τ, GM still ∞"),
    "fig5_11.better": ("under the modified cost (5-7) (our default reading) (5-13) scores 8.77 "
                       "and (5-14) 19.46, so the cost does not rank them as the thesis says; the "
                       "responses do: (5-13)'s DC gain −2.94 against N_P(0) = −25 leaves the "
                       "inverse 8.5× off at DC"),
})


def _design(case) -> dict:
    return (case.attrs or {}).get("design", {}).get("dob", {})


@register_rows("fig5_5")
def _fig5_5_rows(tf) -> list[Row]:
    from ..design.mp_approx import THESIS_APPROXIMATIONS, score

    rows: list[Row] = []
    eq59 = THESIS_APPROXIMATIONS["5-9"]
    cost59 = score(eq59.n_p, eq59.num, eq59.den)
    seen = set()
    for c in tf.cases.values():
        d = _design(c)
        if "approx_num" not in d:
            continue
        key = (tuple(d["approx_num"]), tuple(d["approx_den"]))
        if key in seen:  # several cases draw the same design (Fig 5.5's three curves)
            continue
        seen.add(key)
        num = ", ".join(num_text(x) for x in d["approx_num"])
        den = ", ".join(num_text(x) for x in d["approx_den"])
        is59 = np.allclose(d["approx_num"], eq59.num) and np.allclose(d["approx_den"], eq59.den)
        rows.append(Row("fig5_5.coefficients", f"N_approx / D_approx ({c.name})",
                        "(−0.183, −5.486, −72.63) / (1, 6.963)" if is59 else "— (ours)",
                        f"({num}) / ({den})", case=c.name))
        cost = d.get("cost_default")
        if cost is not None:
            if is59:
                rows.append(Row("fig5_5.cost59", f"cost of (5-9), default reading ({c.name})",
                                "the optimum (implied)", f"{cost:.4g}", NO_COMPARISON,
                                NO_COMPARISON, c.name))
            else:
                better = cost < cost59
                rows.append(Row("fig5_5.cost", f"cost of our optimum ({c.name})",
                                f"(5-9): {cost59:.4g}", f"{cost:.4g}", f"{cost - cost59:+.3g}",
                                DIFFERS if better else MATCH, c.name))
        if "approx_dc" in d and "n_p_dc" in d:
            err = d["approx_dc"] / d["n_p_dc"] - 1.0
            rows.append(Row("fig5_5.dc", f"A(0) against N_P(0) ({c.name})",
                            "— (not stated)", f"{num_text(d['approx_dc'])} vs {num_text(d['n_p_dc'])}",
                            f"{err:+.1%}", DIFFERS if is59 and abs(err) > 0.01 else
                            NO_COMPARISON, c.name))
    return rows


@register_rows("fig5_7")
def _fig5_7_rows(tf) -> list[Row]:
    gm, pm = THESIS_VALUES["fig5_7.gm"], THESIS_VALUES["fig5_7.pm"]
    rows: list[Row] = []
    for c in tf.cases.values():
        loops = c.loops or {}
        nominal = (loops.get("dob_inner_nominal") or {}).get("margins")
        real = (loops.get("dob_inner") or {}).get("margins")
        if c.attrs.get("analysed_loop") == "dob_inner_nominal" and nominal is not None:
            for row in (compare_number("fig5_7.gm", "inner-loop GM, P = Pm (thesis's case)",
                                       gm, float(nominal.gm_db), case=c.name),
                        compare_number("fig5_7.pm", "inner-loop PM, P = Pm (thesis's case)",
                                       pm, float(nominal.pm_deg), case=c.name)):
                rows.append(dataclasses.replace(row, ours=margin_text(nominal, row.ours)))
        if c.attrs.get("analysed_loop") == "dob_inner" and real is not None:
            d = _design(c)
            text = (f"{num_text(real.gm_db)} dB / {num_text(real.pm_deg)} deg, "
                    f"{'stable' if real.stable else 'UNSTABLE'}")
            rows.append(Row("fig5_7.real", "inner-loop GM / PM with the real NMP plant",
                            "— (not examined)", f"{margin_text(real, text)}; "
                            f"{d.get('description', '')}", case=c.name))
    if not rows:
        rows.append(Row("fig5_7.gm", "inner-loop margins", "GM ∞, PM 90°", "not recorded",
                        verdict=MISSING))
    return rows


@register_rows("fig5_9", "fig5_10")
def _fig5_10_rows(tf) -> list[Row]:
    rows: list[Row] = []
    ref = next((c for c in tf.cases.values() if "rms_vs_" + c.name in
                next(iter(tf.cases.values())).metrics or c.name == "nominal"), None)
    key = f"rms_vs_{ref.name}" if ref is not None else None
    claim = THESIS_VALUES[f"{tf.scenario}.behaviour"]
    rms = {c.name: c.metrics.get(key) for c in tf.cases.values() if key in c.metrics}
    for name, value in rms.items():
        rows.append(Row(f"{tf.scenario}.rms", f"RMS(y − y_nominal) ({name})", NO_COMPARISON,
                        num_text(value), case=name))
    if "controller" in rms and "dob" in rms and rms["dob"]:
        ratio = rms["controller"] / rms["dob"]
        rows.append(Row("fig5_10.reduction", "disturbance reduction by the NMP-DOB "
                        "(RMS controller / RMS dob)", f"“{claim.value}”",
                        f"{ratio:.2f}×", NO_COMPARISON, MATCH if ratio >= 3.0 else DIFFERS,
                        "dob"))
        dob = tf.cases["dob"]
        inner = ((dob.loops or {}).get("dob_inner") or {}).get("margins")
        if inner is not None:
            rows.append(Row("fig5_10.inner", "inner-loop GM with the real plant (dob)",
                            "— (ours: ≥ 6 dB by the choice of τ_Q)",
                            margin_text(inner, f"{num_text(inner.gm_db)} dB"),
                            NO_COMPARISON, MATCH if inner.gm_db >= 6.0 - 1e-3 else DIFFERS,
                            "dob"))
            rows.append(Row("fig5_10.design", "NMP-DOB design (dob)", NO_COMPARISON,
                            _design(dob).get("description", ""), case="dob"))
    if "controller" in rms:
        osc = tf.cases["controller"].signals.get("y")
        if osc is not None:
            tail = osc[osc.size // 2:]
            rows.append(Row(f"{tf.scenario}.oscillation", "amplitude of y in the second half "
                            "(controller)", f"“{THESIS_VALUES['fig5_9.behaviour'].value}”",
                            f"±{num_text(float(np.max(np.abs(tail - np.mean(tail)))))}",
                            case="controller"))
    return rows


@register_rows("fig5_11")
def _fig5_11_rows(tf) -> list[Row]:
    from ..design.mp_approx import THESIS_APPROXIMATIONS, score

    claim = THESIS_VALUES["fig5_11.behaviour"]
    rows: list[Row] = []
    errs = {}
    for c in tf.cases.values():
        y, r = c.signals.get("y"), c.signals.get("r")
        if y is None or r is None:
            continue
        errs[c.name] = float(np.sqrt(np.mean((y - r) ** 2)))
        rows.append(Row("fig5_11.rms", f"RMS(y − r) ({c.name})", NO_COMPARISON,
                        num_text(errs[c.name]), case=c.name))
        rows.append(Row("fig5_11.final", f"y at the end of the run ({c.name})", NO_COMPARISON,
                        num_text(float(y[-1])), case=c.name))
    if "original" in errs and "modified" in errs:
        better = errs["modified"] < errs["original"]
        rows.append(Row("fig5_11.closer", "(5-14) closer to the reference than (5-13)",
                        f"“{claim.value}”", "yes" if better else "no", NO_COMPARISON,
                        MATCH if better else DIFFERS))
        a, b = THESIS_APPROXIMATIONS["5-13"], THESIS_APPROXIMATIONS["5-14"]
        s13, s14 = score(a.n_p, a.num, a.den), score(b.n_p, b.num, b.den)
        rows.append(Row("fig5_11.better", "modified cost (5-7) of (5-13) vs (5-14)",
                        "(5-14) better (implied)", f"{s13:.4g} vs {s14:.4g}", NO_COMPARISON,
                        MATCH if s14 < s13 else DIFFERS))
    return rows


WHY.update({
    "mc.pm_spread": ("the thesis shows the overlay without margins; ours: ±10 % on every nonzero "
                     "plant coefficient (uniform) undoes the controller's near-cancellation of the "
                     "lightly damped phugoid for some samples, so PM spreads although no sample "
                     "goes unstable"),
})


@register_rows("fig5_4_sweep", "fig5_8_sweep")
def _mc_rows(tf) -> list[Row]:
    from ..traces import read_sweep

    runs, unc = THESIS_VALUES["mc.runs"], THESIS_VALUES["mc.uncertainty"]
    sw = read_sweep(tf.path)
    summary = sw.summary
    rows = [compare_number("mc.runs", "Monte Carlo runs", runs, float(summary["n"]))]
    rel = [p for p in (sw.parameter_info or []) if isinstance(p, dict)]
    widths = sorted({float(p.get("width", p.get("half_width", 0.1))) * 100 for p in rel
                     if p.get("relative")}) if rel else []
    rows.append(Row("mc.uncertainty", "parameter uncertainty", f"{unc.stated} % (which "
                    "parameters and distribution not stated)",
                    "±10 % uniform on every nonzero plant coefficient" if not widths else
                    f"±{', '.join(num_text(w) for w in widths)} % uniform", NO_COMPARISON,
                    NO_COMPARISON))
    for name, c in summary["cases"].items():
        rows.append(Row(f"{tf.scenario}.unstable", f"unstable samples ({name})",
                        "— (overlay only)", f"{c['unstable']}/{c['n']} "
                        f"({c['unstable_share']:.0%})", case=name))
        for key, unit in (("gm_db", "dB"), ("pm_deg", "deg")):
            q = c.get(key) or {}
            if q.get("n_finite"):
                rows.append(Row("mc.pm_spread" if key == "pm_deg" else f"{tf.scenario}.{key}",
                                f"{'GM' if key == 'gm_db' else 'PM'} min / median / max ({name})",
                                "— (not stated)", f"{num_text(q['min'])} / {num_text(q['p50'])} / "
                                f"{num_text(q['max'])} {unit}", case=name))
    return rows


# --------------------------------------------------------------------------------------------
# Fig 5.3
# --------------------------------------------------------------------------------------------

@register_rows("fig5_3")
def _fig5_3_rows(tf: TraceFile) -> list[Row]:
    gm, pm = THESIS_VALUES["fig5_3.gm"], THESIS_VALUES["fig5_3.pm"]
    cases = [c for c in tf.cases.values() if c.margins is not None]
    if not cases:
        return [Row("fig5_3.gm", "gain margin", f"{gm.stated} {gm.unit}", "not recorded",
                    verdict=MISSING),
                Row("fig5_3.pm", "phase margin", f"{pm.stated} {pm.unit}", "not recorded",
                    verdict=MISSING)]
    rows = []
    for c in cases:
        tag = f" ({c.name})" if len(cases) > 1 else ""
        for row in (compare_number("fig5_3.gm", f"gain margin{tag}", gm,
                                   maybe_float(c.margins.gm_db), case=c.name),
                    compare_number("fig5_3.pm", f"phase margin{tag}", pm,
                                   maybe_float(c.margins.pm_deg), case=c.name)):
            rows.append(dataclasses.replace(row, ours=margin_text(c.margins, row.ours)))
    return rows
