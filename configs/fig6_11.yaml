# Thesis Fig 6.11: responses under the artificial varying delay of Fig 6.10, without (red) and
# with (blue) the adaptive Smith predictor. Caption: "Red and blue curves show system responses
# under artificial varying time delay. The loop in the presence (blue) and absence (red) of new
# SP approach produces radically different responses."
#
# Delay τ(t) = 8 + 2 sin(2πt/80) s (the thesis gives no profile, see configs/fig6_10.yaml);
# reference: a square wave between 0 and 1, period 34 s (the estimator needs the excitation; a
# constant step leaves the taps unexcited). dt = 50 ms, estimator every step, tau_max = 12 s.
# Divergence bound 100 (100× the reference step).
#
# Further cases, measured beside the thesis's two:
#   oracle_sp       (grey)   — the classical SP given the true τ(t) (its model delay is the same
#                              schedule, at the model's input like the plant's): the best an SP
#                              can do. Even it does not track r exactly: with a varying input
#                              delay the integrating plant integrates a time-warped u, which no
#                              SP feedback sees (e = r − y_model once y is cancelled exactly);
#   adaptive_098_nocap (orange) — λ = 0.98 with the trace cap off (the thesis's plain RLSWF):
#                              between the reference's edges the regressor barely moves, P grows
#                              like λ^(−m) (wind-up) and the next edge gives a large, noisy
#                              correction;
#   adaptive_098    (purple) — λ = 0.98 with the default cap (trace P ≤ 100·n·p0).
name: fig6_11
description: responses under the varying delay 8 + 2 sin(2πt/80) s, without and with the adaptive SP (thesis Fig 6.11)
time: {dt: 0.05, t_end: 400}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: square, offset: 0.5, amplitude: 0.5, period: 34.0}
delay: {type: sinusoidal, mean: 8.0, amplitude: 2.0, period: 80.0}
divergence: {bound: 100.0}
metrics: {reference_case: oracle_sp}
figure:
  kind: time
  signals: [y]
  title: "Fig 6.11 — responses under the varying delay, without and with the adaptive SP"
  colors: {oracle_sp: "0.6", no_sp: red, adaptive_sp: blue, adaptive_098_nocap: orange,
           adaptive_098: purple}
  labels:
    oracle_sp: "classical SP given the true τ(t) (oracle)"
    no_sp: "no SP"
    adaptive_sp: "adaptive SP (λ = 0.995)"
    adaptive_098_nocap: "adaptive SP, λ = 0.98, no trace cap"
    adaptive_098: "adaptive SP, λ = 0.98, default trace cap (100·n·p0)"
  focus: [adaptive_sp, oracle_sp]   # blue, against the oracle; red (no SP) diverges: clipped
fast:
  time: {t_end: 200}
cases:
  oracle_sp:
    compensators:
      - {type: smith, tau: {type: sinusoidal, mean: 8.0, amplitude: 2.0, period: 80.0}}
  no_sp: {}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat]}
  adaptive_098_nocap:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.98, p0: 100.0,
         trace_cap: null}
    record: {signals: [smith/y_hat, smith/tau_hat]}
  adaptive_098:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.98, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat]}
