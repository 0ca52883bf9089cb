# Delay tracking on a first-order-plus-dead-time plant (issue 13): P = 1/(10s + 1) under a PI
# controller tuned for the delay-free plant, K = 2(10s + 1)/(10s) (its zero cancels the plant's
# pole: the SP's inner loop is L = K·P = 0.2/s, a first-order closed loop with τ_cl = 5 s), and
# an input delay that steps between values in 10 … 30 s at random times. The times and values
# were drawn once and are written here (numpy default_rng(13): intervals U(150, 350) s, values
# U(10, 30) s):
#     t  [s]:    0     323    644    956.2  1158.5  1324   1663.2
#     τ  [s]: 10.05  28.21  29.7   15.73   26.27   11.65  18.77
# Excitation: a square wave between 0 and 1, period 40 s (the SP loop settles in ≈ 20 s + τ);
# measurement noise U(±1e-3), held 0.1 s (one step).
#
# Settling window after each delay step: 60 s — the next edge of the reference comes within
# 20 s, its response arrives τ ≤ 30 s later, and a few seconds of it tell the delay. The report
# gives, per step, the share of the time from step + 60 s to the next step in which τ̂ is within
# 10 % of τ (target ≥ 90 %), for each estimator:
#   delay_bank       (green)  — delay_estimating_smith (Fig 3.4): grid 0 … 35 s every 0.1 s,
#                               increments over 0.5 s (against the measurement noise: see
#                               configs/delay_estimation_mc.yaml);
#   adaptive_sp      (blue)   — adaptive_smith with the increments estimator (T = 0.5 s, 72
#                               taps);
#   adaptive_sp_taps (orange) — adaptive_smith, τ̂ from its own FIR taps (the thesis's);
#   oracle_sp        (grey)   — the classical SP given the true τ(t) (no estimate; the response
#                               an SP can reach).
name: delay_steps
description: FOPDT plant 1/(10s+1) with a PI, input delay stepping between 10 and 30 s at random times, and the online delay estimates
time: {dt: 0.1, t_end: 2000}
plant: {type: tf, num: [1.0], den: [10.0, 1.0]}
controller: {type: tf, num: [20.0, 2.0], den: [10.0, 0.0], discretization: tustin}
reference: {type: square, offset: 0.5, amplitude: 0.5, period: 40.0}
delay:
  type: piecewise_constant
  times: [0.0, 323.0, 644.0, 956.2, 1158.5, 1324.0, 1663.2]
  values: [10.05, 28.21, 29.7, 15.73, 26.27, 11.65, 18.77]
noise: {type: uniform, amplitude: 1.0e-3, hold: 0.1}
divergence: {bound: 100.0}
analysis: {margins: false}
metrics: {reference_case: oracle_sp}
record: {signals: [smith/tau_hat]}
figure:
  kind: time
  signals: [smith/tau_hat]
  title: "Delay steps 10 … 30 s on 1/(10s + 1) with a PI: online delay estimates τ̂ against τ(t)"
  colors: {delay_bank: green, adaptive_sp: blue, adaptive_sp_taps: orange}
  labels:
    delay_bank: "τ̂ from the delay bank (Fig 3.4)"
    adaptive_sp: "τ̂ from increments Δy_n → Δy"
    adaptive_sp_taps: "τ̂ from the SP's own FIR taps"
  focus: [delay_bank, adaptive_sp, adaptive_sp_taps]
  panels:
    "delay bank (online delay estimator, Fig 3.4)": [delay_bank]
    "increments Δy_n → Δy (separate FIR RLS)": [adaptive_sp]
    "the SP's own FIR taps (the thesis's estimator)": [adaptive_sp_taps]
fast:
  time: {t_end: 700}
cases:
  delay_bank:
    compensators:
      - {type: delay_estimating_smith, tau_max: 35.0, tau_initial: 20.0, span: 0.5}
    record: {signals: [smith/tau_hat, smith/tau_confidence, smith/tau_held, smith/y_hat]}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 35.0, sample_time: 0.5, forgetting: 0.995, p0: 100.0,
         delay_estimate: increments, delay_forgetting: 0.99}
    record: {signals: [smith/tau_hat, smith/tau_confidence, smith/y_hat]}
  adaptive_sp_taps:
    compensators:
      - {type: adaptive_smith, tau_max: 35.0, sample_time: 0.5, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/tau_hat, smith/tau_confidence, smith/y_hat]}
  oracle_sp:
    compensators:
      - type: smith
        tau:
          type: piecewise_constant
          times: [0.0, 323.0, 644.0, 956.2, 1158.5, 1324.0, 1663.2]
          values: [10.05, 28.21, 29.7, 15.73, 26.27, 11.65, 18.77]
    record: {signals: [smith/y_hat]}
