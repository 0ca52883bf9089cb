# Thesis Fig 7.5: the H∞ loop with an input delay τ = 10 s and the input disturbance d = sin t
# (added to the control signal at the plant), unit step reference, without (red) and with (blue)
# the adaptive Smith predictor of ch. 6. Caption: "Blue and red curves show system responses in
# the presence and absence of new adaptive SP design, respectively."
#
# Measured: both diverge. `no_sp` diverges as in Fig 6.8 (the delay alone does that); the
# adaptive SP alone diverges too, within the first τ (its estimator fits y ≈ FIR(y_n) to data
# the disturbance moves, and the prediction it feeds back is thrown off). This is in line with
# the thesis's ch. 7.4: "in the presence of disturbance and time delay, adaptive SP design alone
# is not sufficient".
#
# Divergence bound 1e4 (for every loop signal): the disturbance alone swings y by |P(j1)| = 113
# open loop and the H∞ controller's u is larger still, so the bound of Fig 6.9 (100) would stop
# bounded cases; 1e4 is the bound of Fig 7.6, where it separates the bounded combined cases from
# the others. (With a bound of 1e6 the adaptive SP is not stopped: y peaks at 7e4 and swings
# ±100 at the end — no usable response either.)
name: fig7_5
description: H∞ loop, τ = 10 s and d = sin t, without and with the adaptive Smith predictor (thesis Fig 7.5)
time: {dt: 0.05, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 10.0}
disturbance: {type: sine, amplitude: 1.0, omega: 1.0}
divergence: {bound: 1.0e4}
figure:
  kind: time
  signals: [y, smith/tau_hat]
  title: "Fig 7.5 — τ = 10 s, d = sin t: without and with the adaptive SP"
  colors: {no_sp: red, adaptive_sp: blue}
  labels:
    no_sp: "no SP"
    adaptive_sp: "adaptive SP (RLS, λ = 0.995, τ unknown)"
  focus: [adaptive_sp]   # blue; red (no SP) diverges to the bound 1e4: clipped
fast:
  time: {t_end: 100}
cases:
  no_sp: {}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat]}
