# Thesis Fig 6.10: the artificial varying time delay, here with the adaptive SP's online estimate
# of it. The thesis shows the delay but gives no formula; we use
#     τ(t) = 8 + 2 sin(2πt/80) s      (6 … 10 s, period 80 s; `sinusoidal` delay block)
# and the loop of Fig 6.9 (H∞ controller, dt = 50 ms, estimator every step, tau_max = 12 s).
#
# Excitation: the FIR taps only learn where the nominal model's output y_n moves. Under a
# constant step reference they go unexcited, and the estimate wanders off (to tau_max or 0), so
# the reference here is a square wave between 0 and 1, period 34 s (17 s per level: the SP loop
# settles in ≈ 16 s at τ = 10 s). Each edge tells the estimator the delay at that moment;
# between edges nothing new arrives while the delay keeps moving (up to 2.7 s in 17 s), so the
# estimate can only be a staircase that follows τ(t) edge by edge.
#
# Three delay estimates (the first two cases run the same thesis SP, λ = 0.995, and differ
# only in smith/tau_hat; the third is a Smith predictor of its own):
#   adaptive_sp       (blue)   — `delay_estimate: increments`: a separate FIR from Δy_n to
#                                Δy_meas (same taps, weighted to the edges), not acting on the
#                                loop; under a varying delay Δy ≈ (1 − τ̇)·Δy_n(t − τ) is still an
#                                FIR while the levels drift apart;
#   adaptive_sp_taps  (orange) — `delay_estimate: taps`: the lag of the dominant taps of the SP's
#                                own estimator (the thesis's FIR on y_n); it fails here: the
#                                integrating plant accumulates the time warp of the varying
#                                delay, y is not an FIR of y_n, and the 242 taps fit it with
#                                large ± values whose argmax jumps between 0 and tau_max.
#   delay_bank        (green)  — `delay_estimating_smith` (thesis Fig 3.4, ours): the delay is
#                                an explicit parameter, a bank of one-gain fits Δy ≈ g·Δy_n(k − d)
#                                over a 50 ms grid 0 … 12 s, chosen with hysteresis, refined
#                                between grid points, with a confidence (contrast × excitation);
#                                below 0.5 it holds its last confident value
#                                (docs/methods/delay_estimation.md). It acts on the loop: the SP's
#                                delayed branch is y_n(t − τ̂). Same loop, settings and horizon.
#                                Between edges nothing tells any estimator the delay: an ideal
#                                staircase, exact at each edge's arrival and held, is within 10 %
#                                57 % of the time after 60 s — the bound this excitation allows.
name: fig6_10
description: the artificial varying delay 8 + 2 sin(2πt/80) s and the adaptive SP's estimate of it (thesis Fig 6.10)
time: {dt: 0.05, t_end: 400}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: square, offset: 0.5, amplitude: 0.5, period: 34.0}
delay: {type: sinusoidal, mean: 8.0, amplitude: 2.0, period: 80.0}
divergence: {bound: 100.0}
record: {signals: [smith/y_hat, smith/tau_hat, smith/tau_confidence, smith/tau_hat_taps]}
figure:
  kind: time
  signals: [smith/tau_hat]
  title: "Fig 6.10 — varying delay τ(t) = 8 + 2 sin(2πt/80) s and its online estimate τ̂"
  colors: {adaptive_sp: blue, adaptive_sp_taps: orange, delay_bank: green}
  labels:
    adaptive_sp: "τ̂ from increments Δy_n → Δy (square-wave reference)"
    adaptive_sp_taps: "τ̂ from the SP's own taps (thesis FIR on y_n)"
    delay_bank: "τ̂ from the delay bank (Fig 3.4: delay as the parameter, held when unsure)"
  focus: [adaptive_sp, adaptive_sp_taps, delay_bank]
  panels:   # one estimate per panel, each against the true τ(t)
    "estimate from the increments Δy_n → Δy": [adaptive_sp]
    "estimate from the SP's own FIR taps (the thesis's estimator)": [adaptive_sp_taps]
    "estimate from the delay bank (online delay estimator, Fig 3.4)": [delay_bank]
fast:
  time: {t_end: 200}
cases:
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0,
         delay_estimate: increments, delay_forgetting: 0.99}
  adaptive_sp_taps:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat, smith/tau_confidence]}
  delay_bank:
    compensators:
      - {type: delay_estimating_smith, tau_max: 12.0, forgetting: 0.98, hysteresis: 0.1,
         resolution: 1.0, hold_below: 0.5, tau_initial: 8.0}
    record: {signals: [smith/y_hat, smith/tau_hat, smith/tau_confidence, smith/tau_held]}
