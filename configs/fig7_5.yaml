# Thesis Fig 7.5: the H∞ loop with an input delay τ = 10 s and the input disturbance d = sin t
# (added to the control signal at the plant), unit step reference, without (red) and with (blue)
# the adaptive Smith predictor of ch. 6. Caption: "Blue and red curves show system responses in
# the presence and absence of new adaptive SP design, respectively."
#
# Like for like with Fig 7.6: `adaptive_sp` uses the estimator settings of the combined case
# there (λ = 0.999, P0 = 1e2, τ_max = 12 s); `adaptive_sp_ch6` those of Fig 6.9 (λ = 0.995);
# `classical_sp` is the exact Smith predictor, what any delay compensator can reach at best.
# Every case runs 200 s (20 delays) with a divergence bound of 1e8 on every loop signal, so a
# case stops only when it really grows without bound (the report gives the growth rate).
#
# Measured (200 s): `no_sp` grows without bound (as in Fig 6.8); `adaptive_sp` has a transient
# to |y| ≈ 1.4e5 (peak at 31.8 s), then finds τ̂ = 10.00 s (from 26.9 s) and stays bounded with
# y swinging ±89.2 around the step — the exact SP's swing (±89.2): the delay is compensated, the
# disturbance is not, which is the thesis's ch. 7.4 "adaptive SP design alone is not sufficient".
# At the ch. 6 settings the transient reaches 3.6e5 and τ̂ is lost (0.05 s) at ≈ 131 s.
name: fig7_5
description: H∞ loop, τ = 10 s and d = sin t, without and with the adaptive Smith predictor (thesis Fig 7.5)
time: {dt: 0.05, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 10.0}
disturbance: {type: sine, amplitude: 1.0, omega: 1.0}
divergence: {bound: 1.0e8}
figure:
  kind: time
  signals: [y, smith/tau_hat]
  title: "Fig 7.5 — τ = 10 s, d = sin t: without and with the adaptive SP"
  colors: {no_sp: red, adaptive_sp: blue, adaptive_sp_ch6: cyan, classical_sp: green}
  labels:
    no_sp: "no SP"
    adaptive_sp: "adaptive SP (RLS, λ = 0.999, τ unknown)"
    adaptive_sp_ch6: "adaptive SP, ch. 6 settings (λ = 0.995)"
    classical_sp: "classical SP (exact delay and model)"
  focus: [adaptive_sp]   # blue, with its transient; red (no SP) grows to the bound 1e8: clipped
  panels:
    "every case": {}
    "after the transient: the adaptive SP against the exact SP":
      cases: [classical_sp, adaptive_sp]
      signals: [y]
      focus: [classical_sp, adaptive_sp]
      t_range: [60.0, 200.0]
cases:
  # drawn in this order: the thesis's red and blue last, on top
  classical_sp:
    compensators: [{type: smith}]
  adaptive_sp_ch6:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat]}
  no_sp: {}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat]}
