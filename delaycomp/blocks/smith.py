"""Smith predictors in the ``feedback`` slot: classical (Fig 3.1) and adaptive (Figs 6.2–6.5).

``smith`` is the classical SP (eq. 3-1, 3-2), with a model and a model delay; ``adaptive_smith``
identifies the delayed plant online by RLS with forgetting factor (ch. 6.2), with no delay
measurement, and reads the delay back from its FIR taps.

Method: docs/methods/smith_predictor.md
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from ..errors import TopologyError
from ..loop import DelayElement, LTIElement, RLSElement, Term, signal_sum, summing_element
from ..registry import register
from ..scenario.ranges import MultipleOfDt
from .base import Compensator, Params
from .parameters import LTIModel, ModelDelay

__all__ = ["AdaptiveSmithPredictor", "SmithPredictor"]

#: ``trace_cap: auto``, as a multiple of the initial trace n·p0. With the cap at n·p0 itself it
#: binds on almost every update, and scaling P back to a fixed trace cancels the 1/λ of eq. 4-14:
#: the estimator becomes constant-trace and λ stops mattering (measured: λ = 0.98 and 0.995 gave
#: identical responses under the varying delay of Fig 6.10). At 100·n·p0 it only stops the wind-up
#: at rest (λ = 0.98 without a cap reached trace P ≈ 9·10¹⁵ under a constant step and skipped
#: two thirds of its updates).
_AUTO_CAP = 100.0

#: The increments delay estimator's trace cap, as a multiple of its initial trace n·p0: high
#: enough never to act on an excited estimator, low enough that P/λ^m cannot overflow at rest.
_OVERFLOW_GUARD = 1e6

#: "Within a few taps of tau_max": a dominant tap at a lag of tau_max/T − this or more is
#: reported. A delay beyond the FIR's last lag is fitted by its last taps (the FIR extrapolates
#: y_n there: the largest weight lands on the last tap or the one before), and below that the
#: estimate is resolved to ±1 tap (a fractional delay splits over two neighbours,
#: delay_from_taps weighs i*−1 … i*+1), so a dominant tap within two taps of tau_max cannot be
#: told from a delay at or beyond it.
EDGE_TAPS = 2


# --------------------------------------------------------------------------------------------
# Classical Smith predictor
# --------------------------------------------------------------------------------------------

@register("smith", kind="compensator")
class SmithPredictor(Compensator):
    summary = ("classical Smith predictor (Fig 3.1, eq. 3-1/3-2): e = r − [y_meas + P_m·u − "
               "P_m·e^(−sτ_m)·u]; needs a model and the delay; records smith/y_hat")
    slot = "feedback"

    class Params(Params):
        model: LTIModel = Field(None, description="model P_m as an lti block (default: the "
                                                  "case's plant, discretised the same way)")
        tau: ModelDelay = Field(None, description="model delay τ_m: seconds, or a delay block (e.g. "
                                           "the case's own varying schedule, an oracle); "
                                           "default: the case's constant delay τ_i + τ_o "
                                           "(required when it varies)",
                         json_schema_extra={"unit": "s"})

    def build(self, loop) -> None:
        import control

        from ..loop import LoopSpec

        p = self.params
        sys, method, every, blk = loop.model(p.model)
        if p.tau is None:
            tau = loop.constant_loop_delay("smith")
        elif isinstance(p.tau, float):
            tau = p.tau
        else:
            tau = np.asarray(p.tau.schedule(loop.t), float)
            if float(np.max(tau)) >= loop.case.time.t_end:
                raise TopologyError(f"smith: the model delay reaches {np.max(tau):g} s, not "
                                    f"shorter than the run ({loop.case.time.t_end:g} s)")
            if np.ptp(tau) == 0.0:
                tau = float(tau[0])
        u_src = loop.u_source
        # the undelayed model, and the delayed one with the delay at its input, as the plant's
        # input delay (for a constant delay the same as delaying the model's output)
        loop.add(LTIElement("smith/model", sys, ((Term(u_src),),), ("smith/y_model",),
                            method=method, every=every))
        if np.isscalar(tau) and tau == 0.0:
            loop.add(summing_element("smith/y_hat", (Term("smith/y_model"),)))
        else:
            loop.add(DelayElement("smith/model_delay", signal_sum(u_src), "smith/u_delayed",
                                  tau))
            loop.add(LTIElement("smith/delayed_model", sys, ((Term("smith/u_delayed"),),),
                                ("smith/y_hat",), method=method, every=every))
        slot = loop.slot("feedback")
        slot.extend([Term("smith/y_model", -1.0), Term("smith/y_hat", 1.0)])
        loop.record_signal("smith/y_hat", "smith/y_hat", "plant output units")
        loop.record_signal("smith/y_model", "smith/y_model", "plant output units")

        exact_model = p.model is None or _same_tf(sys, loop.plant_model)
        exact_delay = _same_delay(loop, tau)
        ideal = control.series(loop.controller_model, sys)
        before = loop.loops.get("main")
        loop.keep_uncompensated()
        loop.loops["ideal"] = LoopSpec(
            ideal, 0.0, "L_ideal = K·P_m, no delay: the SP loop the controller sees when model "
                        "and delay are exact (eq. 3-2, 1 + P_m K); a reference, `main` is the "
                        "loop simulated", exact=False)
        loop.loops["main"] = _real_loop(before, ideal, tau, exact_model and exact_delay)
        loop.design["smith"] = {"kind": "classical",
                                "tau_model": (float(tau) if np.isscalar(tau)
                                              else p.tau.spec()),
                                "tau_case_max": loop.loop_delay, "model_exact": exact_model,
                                "delay_exact": exact_delay, "u_source": u_src,
                                "model": blk.spec(), "model_tf": loop.coefficients(blk)}


def _real_loop(before, ideal, tau, exact: bool):
    """The SP loop as simulated, broken at the controller output.

    The controller sees e = r − [y_meas + P_m·u − P_m·e^(−sτ_m)·u] (eq. 3-1, the elements
    above), so cutting at u gives L = L_before + K·P_m·(1 − e^(−sτ_m)) with L_before = K·P·e^(−sτ)
    the loop without the SP (or what a compensator before it made of it, e.g. a DOB's eq. 5-11):

        L = K·[P·e^(−sτ) + P_m·(1 − e^(−sτ_m))],      1 + L = eq. 3-4's denominator.

    With P_m = P and τ_m = τ the delayed terms cancel and L = K·P_m (eq. 3-2), the ideal loop
    itself. A time-varying model delay, or a loop before the SP that is no real loop, leaves no
    LTI expression: then ``main`` is the ideal loop, marked ``exact=False`` unless model and
    delay are exact.
    """
    from ..analysis.open_loop import DelaySum
    from ..loop import LoopSpec

    ideal_desc = "L = K·P_m, no delay (eq. 3-2, 1 + P_m K)"
    if before is not None and before.exact and np.isscalar(tau):
        terms = DelaySum([(before.system, before.delay), (ideal, 0.0), (-ideal, float(tau))])
        if terms.single() is not None:  # the delayed terms cancelled: the ideal loop is real
            return LoopSpec(ideal, 0.0, f"{ideal_desc}; model and delay exact, so this is the "
                                        "real loop")
        return LoopSpec(terms, 0.0,
                        f"L = L_before + K·P_m·(1 − e^(−sτ_m)), τ_m = {float(tau):g} s: the real SP "
                        "loop, model and delay as simulated (K·[P·e^(−sτ) + P_m·(1 − e^(−sτ_m))] "
                        "without other compensators; 1 + L is eq. 3-4's denominator); "
                        f"L_before: {before.description}")
    if exact and (before is None or before.exact):
        return LoopSpec(ideal, 0.0, f"{ideal_desc}; model and (varying) delay exact, so this "
                                    "is the real loop")
    why = ("the model delay varies" if not np.isscalar(tau) else
           "the loop before the SP is not the real one")
    return LoopSpec(ideal, 0.0, f"{ideal_desc}; NOT the real loop ({why}): judge stability by "
                                "the simulation", exact=False)


def _same_tf(a, b) -> bool:
    import control

    ta, tb = control.tf(a), control.tf(b)
    na, da = np.ravel(ta.num[0][0]), np.ravel(ta.den[0][0])
    nb, db = np.ravel(tb.num[0][0]), np.ravel(tb.den[0][0])
    if na.size != nb.size or da.size != db.size:
        return False
    sa, sb = da[0], db[0]
    return bool(np.allclose(na / sa, nb / sb, rtol=1e-9, atol=1e-12)
                and np.allclose(da / sa, db / sb, rtol=1e-9, atol=1e-12))


def _same_delay(loop, tau) -> bool:
    """The model delay equals the case's τ_i + τ_o at every step."""
    case = loop.case
    total = (np.asarray(case.delay.schedule(loop.t), float)
             + np.asarray(case.output_delay.schedule(loop.t), float))
    return bool(np.all(np.abs(total - tau) <= 1e-12))


# --------------------------------------------------------------------------------------------
# Adaptive Smith predictor
# --------------------------------------------------------------------------------------------

@register("adaptive_smith", kind="compensator")
class AdaptiveSmithPredictor(Compensator):
    summary = ("adaptive Smith predictor (Figs 6.2–6.5): RLS with forgetting factor identifies "
               "the delayed plant online, no delay measurement; e = r − (y_meas − ŷ) − y_n; "
               "records smith/y_hat, smith/tau_hat, smith/y_n and the estimator's θ")
    slot = "feedback"

    class Params(Params):
        model: LTIModel = Field(None, description="nominal model P_n as an lti block (default: "
                                                  "the "
                                             "case's plant)")
        tau_max: float = Field(..., gt=0, allow_inf_nan=False,
                               description="upper bound of the delay: sizes the FIR "
                                           "(taps_for(tau_max, sample_time)); not the delay",
                               json_schema_extra={"unit": "s"})
        sample_time: Annotated[float, MultipleOfDt] = Field(
            0.05, gt=0, description="estimator period T (a whole multiple of dt)",
            json_schema_extra={"unit": "s"})
        forgetting: float = Field(0.995, gt=0, le=1, description="forgetting factor λ (1: "
                                                                  "plain RLS)")
        p0: float = Field(100.0, gt=0, allow_inf_nan=False,
                          description="initial covariance P(0) = p0·I")
        trace_cap: float | Literal["auto"] | None = Field(
            "auto", description="wind-up protection: trace P is scaled down to this; auto: "
                                "100·n·p0 (binds only at rest; a cap at n·p0 would bind every "
                                "step and cancel λ); null: off (the thesis's RLSWF, winds up "
                                "at λ < 1 while the regressor does not excite)")
        dead_zone: float = Field(0.0, ge=0, allow_inf_nan=False,
                                 description="no update while |y − ŷ| <= dead_zone",
                                 json_schema_extra={"unit": "plant output units"})
        freeze_above: float | None = Field(None, gt=0, description="no update while |y − ŷ| "
                                                                    "> freeze_above",
                                           json_schema_extra={"unit": "plant output units"})
        prior: Literal["zeros"] | float = Field(
            "zeros", description="θ(0): zeros, or a delay in s: the exact nominal SP with that "
                                 "delay (a unit tap there; split over two taps when "
                                 "fractional)")
        regressor: Literal["fir_model", "fir_u", "arx"] = Field(
            "fir_model", description="fir_model: FIR of the nominal output y_n (works); fir_u: "
                                     "FIR of u (fails on an integrating plant); arx: u taps and "
                                     "the output's past (one-step prediction)")
        ar_taps: int | None = Field(None, ge=1, le=50, description="arx: number of output "
                                                                   "taps (default: the "
                                                                   "model's order)")
        variant: Literal["thesis", "identified_model"] = Field(
            "thesis", description="thesis: Figs 6.2–6.5; identified_model: the undelayed "
                                  "branch is the identified model too (settles at r under a "
                                  "gain error)")
        gain_prior: float = Field(1.0, allow_inf_nan=False,
                                  description="identified_model: initial identified gain ĝ")
        gain_p0: float = Field(1e-3, gt=0, allow_inf_nan=False,
                               description="identified_model: initial covariance of ĝ (small: "
                                           "ĝ adapts slowly, the taps fast)")
        delay_estimate: Literal["taps", "increments", "none"] = Field(
            "taps", description="smith/tau_hat from: taps — the SP's own FIR on y_n (the "
                                "thesis's estimator); increments — a separate FIR from Δy_n "
                                "to Δy_meas that does not act on the loop (robust under a "
                                "varying delay); none — no delay estimate (the "
                                "identified_model variant then runs one FIR estimator less)")
        delay_forgetting: float | None = Field(None, gt=0, le=1,
                                               description="increments: its forgetting factor "
                                                           "(default: forgetting)")
        forgetting_law: Literal["constant", "variable"] = Field(
            "constant", description="constant — the thesis's RLSWF, λ = forgetting; variable "
                                    "— RLSWVF (ch. 4.4): λ(m) = 1 − e²/(Σ₀(1 + φᵀPφ)) "
                                    "clamped to [forgetting_min, 1] (Fortescue, Kershenbaum "
                                    "& Ydstie 1981), in every estimator of the block; "
                                    "records smith/forgetting")
        sigma0: float = Field(1e-2, gt=0, allow_inf_nan=False,
                              description="variable law: Σ₀, the expected noise energy × "
                                          "the memory (an error e with e² ≈ Σ₀ forgets "
                                          "fully)",
                              json_schema_extra={"unit": "plant output units²"})
        forgetting_min: float = Field(0.9, gt=0, le=1,
                                      description="variable law: lower clamp of λ(m)")
        delay_sigma0: float | None = Field(None, gt=0, allow_inf_nan=False,
                                           description="variable law, increments estimator: "
                                                       "its Σ₀ (its errors are increments, "
                                                       "far smaller; default: sigma0)",
                                           json_schema_extra={"unit": "plant output units²"})
        theta_every: int = Field(10, ge=0, description="store θ every this many estimator "
                                                       "samples (0: final θ only)")
        algorithm: Literal["exact", "fast", "auto"] = Field(
            "exact", description="covariance update: exact — eq. 4-14 on the n × n P, O(n²) "
                                 "per sample; fast — stabilised fast transversal filter, O(n), "
                                 "needs trace_cap null, dead_zone 0, freeze_above null, no "
                                 "arx, no increments and forgetting >= 1 − 1/(2n); its prior "
                                 "is P(0) = p0·diag(λ^i); auto — fast where allowed")

        @field_validator("prior", mode="before")
        @classmethod
        def _prior(cls, v):
            if isinstance(v, str) and v == "zeros":
                return v
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v < 0:
                raise ValueError(f"expected 'zeros' or a delay >= 0 s, found {v!r}")
            return float(v)

        @model_validator(mode="after")
        def _check(self):
            if self.variant == "identified_model" and self.regressor != "fir_model":
                raise ValueError("variant identified_model needs regressor fir_model (its taps "
                                 "act on the nominal model's output)")
            if self.regressor != "arx" and self.ar_taps is not None:
                raise ValueError("ar_taps is for regressor arx only")
            if self.algorithm == "fast":
                # the fast form updates on every sample with one λ and holds no P
                # (estimation.rls.resolve_algorithm); forgetting is checked once n is known
                bad = [(self.trace_cap is not None, f"trace_cap: {self.trace_cap!r} (must be "
                        "null: the fast form holds no P to rescale)"),
                       (self.dead_zone > 0.0, f"dead_zone: {self.dead_zone:g} (must be 0: a "
                        "skipped sample breaks the shift structure)"),
                       (self.freeze_above is not None, f"freeze_above: {self.freeze_above!r} "
                        "(must be null: a skipped sample breaks the shift structure)"),
                       (self.regressor == "arx", "regressor: arx (the fast form is for one "
                        "FIR delay line)"),
                       (self.delay_estimate == "increments", "delay_estimate: increments (its "
                        "estimator always has a trace cap)"),
                       (self.forgetting_law == "variable", "forgetting_law: variable (the "
                        "fast transversal filter's shift structure holds for one constant λ "
                        "only)")]
                why = [msg for hit, msg in bad if hit]
                if why:
                    raise ValueError("algorithm fast is not available with " + "; ".join(why))
            if self.freeze_above is not None and self.freeze_above <= self.dead_zone:
                raise ValueError(f"freeze_above ({self.freeze_above}) must exceed dead_zone "
                                 f"({self.dead_zone})")
            if isinstance(self.prior, float) and self.prior > self.tau_max:
                raise ValueError(f"the prior delay {self.prior} s exceeds tau_max = "
                                 f"{self.tau_max} s")
            return self

    # -- after the run -------------------------------------------------------------------------
    def check_run(self, design, estimates) -> tuple[str, ...]:
        """Warn when the delay estimator's dominant tap (argmax |θ_i| at the end of the run)
        lies within :data:`EDGE_TAPS` taps of tau_max or beyond it: the delay may exceed the
        FIR, and τ̂ then sits on its last taps without a sign that anything is wrong."""
        info = design.get("smith") or {}
        name = info.get("delay_estimator")
        est = estimates.get(name) if name else None
        if est is None or "theta_final" not in est:
            return ()
        n, T, tau_max = int(info["n_taps"]), float(info["sample_time"]), float(info["tau_max"])
        theta = np.asarray(est["theta_final"], float)[:n]
        if not (theta.size and np.all(np.isfinite(theta)) and np.any(theta != 0.0)):
            return ()
        lag0 = int(info.get("first_lag", 0)) if name == "smith/rls" else 0
        lag = lag0 + int(np.argmax(np.abs(theta)))
        if lag * T < tau_max - EDGE_TAPS * T - 1e-9 * T:
            return ()
        return (f"adaptive_smith: the dominant identified FIR tap is at lag {lag} ({lag * T:.4g} "
                f"s), within {EDGE_TAPS} taps ({EDGE_TAPS * T:.3g} s) of tau_max = "
                f"{tau_max:g} s or beyond it (the FIR ends at {(lag0 + n - 1) * T:.4g} s): the "
                f"delay may be longer than tau_max, and the estimate τ̂ then sits on the last "
                f"taps; raise tau_max",)

    # -- sizing --------------------------------------------------------------------------------
    def check_timing(self, dt: float) -> None:
        """The parameters' dt rules, and the FIR's size at this dt (:meth:`sizing`): an
        estimator of more than MAX_PARAMETERS taps is refused when the case is validated."""
        from ..errors import ScenarioError

        super().check_timing(dt)
        try:
            self.sizing(dt)
        except TopologyError as err:
            raise ScenarioError(str(err), key="tau_max") from None

    def sizing(self, dt: float) -> tuple[int, float, int]:
        """``(every, T, n_taps)`` for a loop step ``dt``; clear errors for bad settings."""
        from ..errors import TooManyParametersError
        from ..estimation.rls import MAX_PARAMETERS, taps_for

        p = self.params
        every = round(p.sample_time / dt)
        if every < 1 or abs(every * dt - p.sample_time) > 1e-9 * max(p.sample_time, 1.0):
            raise TopologyError(f"adaptive_smith: sample_time {p.sample_time:g} s is not a whole "
                                f"multiple of the loop's dt = {dt:g} s")
        T = every * dt
        try:
            n = taps_for(p.tau_max, T)
        except TooManyParametersError:
            # fewest taps at the slowest admissible rate: n = ceil(tau_max/T) + 2 <= MAX
            t_min = p.tau_max / (MAX_PARAMETERS - 2)
            k_min = math.ceil(t_min / dt - 1e-9)
            raise TopologyError(
                f"adaptive_smith: tau_max = {p.tau_max:g} s at sample_time = {T:g} s needs "
                f"{math.ceil(p.tau_max / T) + 2} FIR taps, more than MAX_PARAMETERS = "
                f"{MAX_PARAMETERS} (a {math.ceil(p.tau_max / T) + 2}² covariance, all of it "
                f"touched every sample); use sample_time >= {k_min * dt:g} s (a multiple of "
                f"dt = {dt:g} s) or a smaller tau_max") from None
        n_total = n + (self._ar_taps(None) or 0)
        if n_total > MAX_PARAMETERS:
            raise TopologyError(f"adaptive_smith: {n_total} parameters exceed MAX_PARAMETERS = "
                                f"{MAX_PARAMETERS}; use a slower sample_time")
        return every, T, n

    def _ar_taps(self, model_sys) -> int | None:
        p = self.params
        if p.regressor != "arx":
            return None
        if p.ar_taps is not None:
            return p.ar_taps
        return None if model_sys is None else int(model_sys.nstates)

    def _theta0(self, n: int, T: float, lag0: int, *, kind: str) -> tuple[float, ...] | None:
        """Prior θ: a unit tap at the prior delay (``fir``), or the increments' step (``delta``:
        c_i = −1 for lags below the delay)."""
        p = self.params
        if p.prior == "zeros":
            return None
        s = p.prior / T - lag0
        s = max(s, 0.0)
        i0 = math.floor(s + 1e-9)
        f = s - i0 if abs(s - round(s)) > 1e-9 else 0.0
        th = np.zeros(n)
        if kind == "fir":
            if i0 < n:
                th[i0] += 1.0 - f
            if f and i0 + 1 < n:
                th[i0 + 1] += f
        else:  # delta: y_n(m − s) − y_n(m) = −Σ_{i < s} Δy_n(m − i)
            th[:min(i0, n)] = -1.0
            if f and i0 < n:
                th[i0] = -f
        return tuple(float(x) for x in th)

    # -- the loop ------------------------------------------------------------------------------
    def build(self, loop) -> None:
        import control

        from ..loop import LoopSpec

        p = self.params
        sys, method, m_every, blk = loop.model(p.model)
        every, T, n = self.sizing(loop.dt)
        u_src = loop.u_source
        cap = _AUTO_CAP * n * p.p0 if p.trace_cap == "auto" else p.trace_cap
        # RLSWVF (ch. 4.4): the variable law in every estimator of the block
        law = ({"sigma0": p.sigma0, "forgetting_min": p.forgetting_min}
               if p.forgetting_law == "variable" else {})
        common = dict(every=every, forgetting=p.forgetting, trace_cap=cap,
                      dead_zone=p.dead_zone, freeze_above=p.freeze_above,
                      theta_every=p.theta_every, algorithm=p.algorithm, **law)
        lam_out = "smith/forgetting" if law else None
        if p.algorithm == "fast":
            from ..estimation.rls import resolve_algorithm
            try:
                resolve_algorithm("fast", n, forgetting=p.forgetting, trace_cap=cap,
                                  dead_zone=p.dead_zone, freeze_above=p.freeze_above,
                                  fir=True, what="adaptive_smith")
            except ValueError as exc:
                raise TopologyError(str(exc)) from None
        own_tau = {"taps": "smith/tau_hat", "increments": "smith/tau_hat_taps",
                   "none": None}[p.delay_estimate]
        # every τ̂ comes with its confidence (the dominant tap against the runner-up lag)
        own_conf = {"taps": "smith/tau_confidence", "increments": "smith/tau_confidence_taps",
                    "none": None}[p.delay_estimate]
        # the undelayed nominal model y_n = P_n u (strictly proper: no algebraic loop through it)
        loop.add(LTIElement("smith/nominal", sys, ((Term(u_src),),), ("smith/y_n",),
                            method=method, every=m_every))
        target = signal_sum("y_meas")
        slot = loop.slot("feedback")
        estimator = {"taps": "smith/rls", "increments": "smith/rls_delay",
                     "none": None}[p.delay_estimate]
        info: dict[str, Any] = {"kind": "adaptive", "variant": p.variant,
                                "delay_estimator": estimator,
                                "regressor": p.regressor, "tau_max": p.tau_max,
                                "sample_time": T, "every": every, "n_taps": n,
                                "forgetting": p.forgetting, "p0": p.p0,
                                "forgetting_law": p.forgetting_law,
                                **({"sigma0": p.sigma0, "forgetting_min": p.forgetting_min,
                                    "delay_sigma0": p.delay_sigma0} if law else {}),
                                "trace_cap": cap, "prior": p.prior,
                                "delay_estimate": p.delay_estimate,
                                "u_source": u_src, "model": blk.spec(),
                                "model_tf": loop.coefficients(blk)}
        if p.variant == "thesis":
            if p.regressor == "fir_model":
                regs = ((signal_sum("smith/y_n"), n),)
                lag0, ar = 0, 0
                theta0 = self._theta0(n, T, 0, kind="fir")
            else:
                # u has feedthrough from e, which reads ŷ: tap 0 must be a past sample
                ar = self._ar_taps(sys) or 0
                regs = ((signal_sum(u_src), n),)
                lag0 = 1
                theta0 = self._theta0(n, T, 1, kind="fir")
                if theta0 is not None and ar:
                    theta0 = theta0 + (0.0,) * ar
            loop.add(RLSElement("smith/rls", regs, target, "smith/y_hat", error="smith/error",
                                tau_hat=own_tau, tau_confidence=own_conf, p0=p.p0,
                                theta0=theta0, ar_taps=ar, forgetting_out=lam_out,
                                first_lag=lag0, **common))
            # e = [r − (y_meas − ŷ)] − y_n
            slot.extend([Term("smith/y_hat", 1.0), Term("smith/y_n", -1.0)])
            info.update({"first_lag": lag0, "ar_taps": ar, "n_parameters": n + ar})
        else:
            # Δy_n over one estimator period; the estimator samples it on its own steps
            loop.add(DelayElement("smith/y_n_prev", signal_sum("smith/y_n"), "smith/y_n_prev",
                                  float(T)))
            delta = (Term("smith/y_n"), Term("smith/y_n_prev", -1.0))
            loop.add(RLSElement("smith/rls_corr", ((delta, n),),
                                (Term("y_meas"), Term("smith/y_gain", -1.0)), "smith/y_corr",
                                error="smith/error", p0=p.p0, forgetting_out=lam_out,
                                theta0=self._theta0(n, T, 0, kind="delta"), **common))
            loop.add(RLSElement("smith/rls_gain", ((signal_sum("smith/y_n"), 1),),
                                (Term("y_meas"), Term("smith/y_corr", -1.0)), "smith/y_gain",
                                p0=p.gain_p0, theta0=(float(p.gain_prior),), **common))
            # the thesis's FIR, for the delay estimate only (it does not act on the loop)
            # (no prior: a prior pulse survives in the directions y_n does not excite and would
            # pin the delay estimate)
            if own_tau is not None:
                loop.add(RLSElement("smith/rls", ((signal_sum("smith/y_n"), n),), target,
                                    "smith/y_hat_fir", tau_hat=own_tau,
                                    tau_confidence=own_conf, p0=p.p0, **common))
            loop.add(summing_element("smith/y_hat", (Term("smith/y_corr"), Term("smith/y_gain"))))
            # e = r − y_meas + ŷ_c   (ŷ_c = ĝ·(y_n delayed − y_n), zero DC gain)
            slot.append(Term("smith/y_corr", 1.0))
            loop.record_signal("smith/y_corr", "smith/y_corr", "plant output units")
            loop.record_signal("smith/y_gain", "smith/y_gain", "plant output units")
            info.update({"gain_prior": p.gain_prior, "gain_p0": p.gain_p0,
                         "n_parameters": (2 if own_tau is not None else 1) * n + 1})
        if p.delay_estimate == "increments":
            # Δy_n → Δy_meas: the same delayed taps, weighted towards the reference's edges;
            # under a varying delay Δy ≈ (1 − τ̇)·Δy_n(t − τ) stays an FIR while the levels
            # drift apart (the integrator accumulates the time warp)
            if "smith/y_n_prev" not in {e.name for e in loop.elements}:
                loop.add(DelayElement("smith/y_n_prev", signal_sum("smith/y_n"),
                                      "smith/y_n_prev", float(T)))
            loop.add(DelayElement("smith/y_meas_prev", signal_sum("y_meas"),
                                  "smith/y_meas_prev", float(T)))
            lam_d = p.forgetting if p.delay_forgetting is None else p.delay_forgetting
            loop.add(RLSElement(
                "smith/rls_delay", (((Term("smith/y_n"), Term("smith/y_n_prev", -1.0)), n),),
                (Term("y_meas"), Term("smith/y_meas_prev", -1.0)), "smith/dy_hat",
                tau_hat="smith/tau_hat", tau_confidence="smith/tau_confidence", every=every,
                forgetting=lam_d, p0=p.p0,
                **({"sigma0": p.sigma0 if p.delay_sigma0 is None else p.delay_sigma0,
                    "forgetting_min": p.forgetting_min} if law else {}),
                forgetting_out="smith/forgetting_delay" if law else None,
                # Δy_n is exactly 0 at rest: P/λ grows there, this only guards overflow
                trace_cap=_OVERFLOW_GUARD * n * p.p0, theta_every=p.theta_every,
                algorithm="exact" if p.algorithm == "fast" else p.algorithm))
            loop.record_signal("smith/tau_hat_taps", own_tau, "s")
            loop.record_signal("smith/tau_confidence_taps", own_conf, "1")
            if law:
                loop.record_signal("smith/forgetting_delay", "smith/forgetting_delay", "1")
            info["delay_forgetting"] = lam_d
        loop.record_signal("smith/y_hat", "smith/y_hat", "plant output units")
        if p.delay_estimate != "none":
            loop.record_signal("smith/tau_hat", "smith/tau_hat", "s")
            loop.record_signal("smith/tau_confidence", "smith/tau_confidence", "1")
        loop.record_signal("smith/y_n", "smith/y_n", "plant output units")
        if law:
            loop.record_signal("smith/forgetting", "smith/forgetting", "1")
        if p.variant == "thesis":
            loop.record_signal("smith/error", "smith/error", "plant output units")
        loop.keep_uncompensated()
        loop.loops["main"] = LoopSpec(
            control.series(loop.controller_model, sys), 0.0,
            "L = K·P_n, no delay: the loop of the exact SP (eq. 3-2), reached once the "
            "estimator has converged to P e^(−sτ) with P = P_n; the adaptive loop is "
            "time-varying, judge it by the simulation", exact=False)
        loop.design["smith"] = info

