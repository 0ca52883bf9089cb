"""Reproduction rows for the delay × plant-uncertainty map (``configs/maps.yaml``).

Imported by :mod:`delaycomp.report` for its registrations. The map is no thesis figure; it is the
measured answer to the thesis's claims about each scheme at large delays and under model error.
Per scheme the rows give the largest delay every sample stays bounded at (per uncertainty
level), the median performance (IAE − τ)/IAE₀ at τ = 10 s, and where the thesis claims
something of that scheme, the claim beside what the map shows. The numbers come from
:func:`delaycomp.analysis.maps.map_cells` — the same the map's cells are coloured from.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.maps import map_cells, tolerated_delays
from .rows import (
    DIFFERS,
    MATCH,
    MISSING,
    NO_COMPARISON,
    WHY,
    Row,
    register_rows,
)
from .thesis_values import THESIS_VALUES

__all__ = ["TRACK_BAND", "final_outputs", "velocity_gain_ratio"]

#: Our reading of "tracks the unit step": the final y within this of 1 (2 %).
TRACK_BAND = 0.02
#: The delay the thesis's delay figures use (Figs 6.8, 6.9, 7.5, 7.6), s.
THESIS_TAU = 10.0

_g = lambda v: f"{v:.3g}"  # noqa: E731 - a local number format


def final_outputs(data, case: str) -> np.ndarray:
    """y at the end of each bounded sample of ``case`` (1 − steady-state error; NaN otherwise)."""
    c = data.cases[case]
    e = np.asarray(c.metrics.get("steady_state_error", np.full(data.n, np.nan)), float)
    return np.where(c.status == "ok", 1.0 - e, np.nan)


def velocity_gain_ratio(data, case: str) -> np.ndarray:
    """Per sample k/k_n: the plant's gain at rest over the nominal one (integrator removed)."""
    c = data.cases[case]

    def k(num, den) -> float:
        # lowest-order nonzero coefficients: the gain of s^m·P at s = 0 (m integrators); the
        # sweep scales only nonzero coefficients, so m is the same for every sample
        num = np.trim_zeros(np.asarray(num, float), "b")
        den = np.trim_zeros(np.asarray(den, float), "b")
        return float(num[-1] / den[-1]) if num.size and den.size else math.nan

    k0 = k(c.attrs["plant_num_nominal"], c.attrs["plant_den_nominal"])
    return np.array([k(nu, de) / k0 for nu, de in zip(c.plant_num, c.plant_den, strict=True)])


def _perf_text(cells: list[dict], tau: float) -> str:
    parts = []
    for c in sorted((c for c in cells if c["tau"] == tau), key=lambda c: c["uncertainty"]):
        if c["n_ok"] < c["n"]:
            v = f"{c['n_ok']}/{c['n']} bounded"
        else:
            v = _g(c["perf"]) if math.isfinite(c["perf"]) else "n/a"
        parts.append(f"{v} (u = {100 * c['uncertainty']:g} %)")
    return ", ".join(parts) if parts else "not in the map"


def _disturbed(data) -> bool:
    """Does the map's scenario inject an input disturbance (``make maps_disturbance``)?"""
    import json

    for c in data.cases.values():
        spec = json.loads(c.attrs.get("frozen_spec_json") or "{}")
        if spec.get("disturbance"):
            return True
    return False


@register_rows("maps_sweep", "maps_disturbance_sweep")
def _map_rows(tf) -> list[Row]:
    from ..design.mp_approx import THESIS_APPROXIMATIONS
    from ..traces import read_sweep

    data = read_sweep(tf.path, max_rows=0)
    cells = map_cells(tf, data)
    labels = tf.figure.get("labels") or {}
    schemes: dict[str, list[dict]] = {}
    for c in cells:
        schemes.setdefault(c["scheme"], []).append(c)
    taus = sorted({c["tau"] for c in cells})
    tau_ref = THESIS_TAU if THESIS_TAU in taus else taus[-1]
    rows: list[Row] = []
    for scheme, sc in schemes.items():
        first = min(sc, key=lambda c: c["tau"])["case"]
        name = str(labels.get(first, scheme)).replace("\n", " ")
        rows.append(Row("maps.tolerance", f"every sample bounded up to τ ({name})",
                        NO_COMPARISON, tolerated_delays(sc), case=scheme))
        rows.append(Row("maps.performance", f"(IAE − τ)/IAE₀ at τ = {tau_ref:g} s ({name})",
                        NO_COMPARISON, _perf_text(sc, tau_ref), case=scheme))
    at = {(c["scheme"], c["tau"], c["uncertainty"]): c for c in cells}

    def cell(scheme: str, u: float = 0.0):
        return at.get((scheme, tau_ref, u))

    none = cell("none")
    if none is not None:
        claim = THESIS_VALUES["fig6_8.behaviour"]
        ok = none["n_ok"] == 0
        rows.append(Row("maps.none", f"H∞ loop alone at τ = {tau_ref:g} s, nominal plant",
                        f"“{claim.value}” (Fig 6.8)",
                        f"{none['n_ok']}/{none['n']} samples bounded",
                        NO_COMPARISON, MATCH if ok else DIFFERS, "none",
                        criterion="“does not work” read as: no sample of the cell stays "
                        "bounded"))
    disturbed = _disturbed(data)
    asp = [c for c in cells if c["scheme"] == "asp" and c["uncertainty"] == 0.0]
    if asp and disturbed:
        claim = THESIS_VALUES["fig7_5.behaviour"]
        every = [c for c in cells if c["scheme"] == "asp"]
        n_ok, n = sum(c["n_ok"] for c in every), sum(c["n"] for c in every)
        insufficient = n_ok < n or any(c["perf"] > 1.5 for c in every)
        rows.append(Row("maps.asp_disturbance", "adaptive SP alone under the disturbance, "
                        "every cell", f"“{claim.value}” (Fig 7.5, d = sin t; here a step)",
                        f"{n_ok}/{n} samples bounded", NO_COMPARISON,
                        MATCH if insufficient else DIFFERS, "asp",
                        criterion="“not sufficient” read as: some sample diverges or some "
                        "cell's (IAE − τ)/IAE₀ exceeds 1.5"))
    elif asp:
        claim = THESIS_VALUES["fig6_9.behaviour"]
        ok = all(c["n_ok"] == c["n"] and c["perf"] <= 1.5 for c in asp)
        perfs = [c["perf"] for c in asp if c["n_ok"] == c["n"]]
        worst = float(np.nanmax(perfs)) if perfs and np.isfinite(perfs).any() else math.nan
        held = "/".join(f"{c['tau']:g}" for c in asp if c["n_ok"] == c["n"]) or "no delay"
        rows.append(Row("maps.asp", "adaptive SP, nominal plant, every delay of the map",
                        f"“{claim.value}” (Fig 6.9; ours: bounded, (IAE − τ)/IAE₀ ≤ 1.5)",
                        f"bounded at τ = {held} s; worst "
                        f"(IAE − τ)/IAE₀ {_g(worst)}", NO_COMPARISON,
                        MATCH if ok else DIFFERS, "asp",
                        criterion="every sample bounded and (IAE − τ)/IAE₀ ≤ 1.5 in every "
                        "nominal cell"))
    if "asp" in schemes:
        # the thesis structure feeds back y_n = P_n·u (the nominal model): at rest y_n = r, so
        # y = (k/k_n)·r with k the plant's velocity gain (one integrator): model error shows
        # in y as a gain error, which is why the adaptive SP's cells degrade with u
        dev, n = 0.0, 0
        for c in schemes["asp"]:
            if c["case"] not in data.cases:
                continue
            ratio = velocity_gain_ratio(data, c["case"])
            ys = final_outputs(data, c["case"])
            ok = np.isfinite(ys) & np.isfinite(ratio)
            if ok.any():
                dev = max(dev, float(np.max(np.abs(ys[ok] - ratio[ok]))))
                n += int(ok.sum())
        if n:
            rows.append(Row("maps.asp_gain", "adaptive SP (thesis structure) under plant "
                            "error: final y against k/k_n (plant's velocity gain over the "
                            "model's)", NO_COMPARISON, f"max |y − k/k_n| = {_g(dev)} over {n} "
                            "samples", case="asp"))
    if "dob_asp" in schemes:
        claim = THESIS_VALUES["fig7_6.behaviour"]
        a = THESIS_APPROXIMATIONS["5-9"]
        ratio = (a.num[-1] / a.den[-1]) / float(np.polyval(a.n_p, 0.0))
        ys = np.concatenate([final_outputs(data, c["case"]) for c in schemes["dob_asp"]
                             if c["case"] in data.cases])
        ys = ys[np.isfinite(ys)]
        dc_text = (f"(A(0)/N_P(0) = {ratio:.4f} without the disturbance)" if disturbed
                   else f"(theory A(0)/N_P(0) = {ratio:.4f})")
        if ys.size:
            tracks = bool(np.all(np.abs(ys - 1.0) <= TRACK_BAND))
            rows.append(Row("maps.dob_asp", "NMP-DOB + adaptive SP (thesis structure): final y, "
                            "every cell", f"“{claim.value}” (Fig 7.6; ours: final y within 2 % of "
                            "the step)", f"{_g(float(np.min(ys)))} … {_g(float(np.max(ys)))} " + dc_text,
                            f"{float(np.median(ys)) - 1.0:+.3g} (median)",
                            MATCH if tracks else DIFFERS, "dob_asp",
                            criterion=f"|final y − 1| ≤ {TRACK_BAND:g} in every bounded "
                            "sample"))
        else:
            rows.append(Row("maps.dob_asp", "NMP-DOB + adaptive SP: final y", claim.value,
                            "no bounded sample", NO_COMPARISON, MISSING, "dob_asp"))
    if "dob_asp_id" in schemes:
        ys = np.concatenate([final_outputs(data, c["case"]) for c in schemes["dob_asp_id"]
                             if c["case"] in data.cases])
        ys = ys[np.isfinite(ys)]
        if ys.size:
            rows.append(Row("maps.dob_asp_id", "NMP-DOB + adaptive SP, identified-model "
                            "variant (ours): final y, every cell", NO_COMPARISON,
                            f"{_g(float(np.min(ys)))} … {_g(float(np.max(ys)))}",
                            case="dob_asp_id"))
    return rows


WHY.update({
    "maps.dob_asp": ("the thesis's adaptive SP (Figs 6.2–6.5) closes the loop on the undelayed "
                     "model output y_n = P_n·u; with the NMP-DOB in the loop (Q(0) = 1) the plant "
                     "acts as the modified model Pm = P_n·A/N_P at low frequency (eq. 5-10), so "
                     "the controller's integrator drives y_n to 1 and y to A(0)/N_P(0), whatever "
                     "the delay and the real plant; the MP approximation (5-9) has a 16 % DC "
                     "error. Our `identified_model` variant, whose predictor correction has zero "
                     "DC gain, reaches 1 (row below)"),
    "maps.asp": "the adaptive SP cannot restore the undelayed response at this delay",
    "maps.none": "the H∞ loop alone stays stable at this delay",
    "maps.asp_disturbance": "the adaptive SP alone copes with this disturbance",
})
