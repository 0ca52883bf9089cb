# RLSWVF (thesis ch. 4.4, named there, not built): the variable forgetting factor against the
# constant λ, on the loop of Fig 6.10/6.11 (H∞ controller, tower trainer, τ(t) = 8 + 2 sin(2πt/80)
# s, square-wave reference of period 34 s, dt = 50 ms, estimator every step, tau_max = 12 s).
# The law (Fortescue, Kershenbaum & Ydstie 1981): λ(m) = 1 − (1 − φᵀK)·e²/Σ₀,
# K = Pφ/(1 + φᵀPφ), clamped to [forgetting_min, 1], in every estimator of the block
# (docs/methods/delay_estimation.md, "RLSWVF").
#   oracle_sp      (grey)   — the classical SP given the true τ(t) (the reference of the RMS);
#   const_0995     (blue)   — constant λ = 0.995 (the SP's FIR), 0.99 (its increments τ̂): the
#                             fig 6.10 case adaptive_sp;
#   const_098      (orange) — constant λ = 0.98 for both;
#   variable       (purple) — RLSWVF, Σ₀ = 1e-4 for both estimators, λ ∈ [0.9, 1];
#   variable_split (green)  — RLSWVF, Σ₀ = 1e-2 for the SP's FIR, 1e-5 for the increments
#                             estimator (its errors are increments, far smaller), λ ∈ [0.9, 1].
name: rlswvf
description: RLSWVF (variable forgetting, ch. 4.4) against a constant λ in the adaptive SP under the varying delay of Figs 6.10/6.11
time: {dt: 0.05, t_end: 400}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: square, offset: 0.5, amplitude: 0.5, period: 34.0}
delay: {type: sinusoidal, mean: 8.0, amplitude: 2.0, period: 80.0}
divergence: {bound: 100.0}
metrics: {reference_case: oracle_sp}
record: {signals: [smith/y_hat, smith/tau_hat]}
figure:
  kind: time
  signals: [y]
  title: "RLSWVF against a constant λ: responses under the varying delay (loop of Fig 6.11)"
  colors: {oracle_sp: "0.6", const_0995: blue, const_098: orange, variable: purple,
           variable_split: green}
  labels:
    oracle_sp: "classical SP given the true τ(t) (oracle)"
    const_0995: "adaptive SP, constant λ = 0.995"
    const_098: "adaptive SP, constant λ = 0.98"
    variable: "adaptive SP, variable λ (RLSWVF), Σ₀ = 1e-4"
    variable_split: "adaptive SP, variable λ (RLSWVF), Σ₀ = 1e-2 / 1e-5"
  focus: [oracle_sp, const_0995, variable, variable_split]
fast:
  time: {t_end: 200}
cases:
  oracle_sp:
    compensators:
      - {type: smith, tau: {type: sinusoidal, mean: 8.0, amplitude: 2.0, period: 80.0}}
    record: {signals: [smith/y_hat]}
  const_0995:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0,
         delay_estimate: increments, delay_forgetting: 0.99}
  const_098:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.98, p0: 100.0,
         delay_estimate: increments, delay_forgetting: 0.98}
  variable:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0,
         delay_estimate: increments, forgetting_law: variable, sigma0: 1.0e-4,
         forgetting_min: 0.9}
    record: {signals: [smith/y_hat, smith/tau_hat, smith/forgetting, smith/forgetting_delay]}
  variable_split:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0,
         delay_estimate: increments, forgetting_law: variable, sigma0: 1.0e-2,
         delay_sigma0: 1.0e-5, forgetting_min: 0.9}
    record: {signals: [smith/y_hat, smith/tau_hat, smith/forgetting, smith/forgetting_delay]}
