# Thesis Fig 6.9: the H∞ loop with an input delay of τ = 10 s, without (red) and with (blue) the
# adaptive Smith predictor of ch. 6 (Figs 6.2–6.5: RLS with forgetting factor identifies the
# delayed plant online; no delay value is given to it, only the bound tau_max = 12 s).
# Caption: "Red and blue curves show system responses when τ = 10 s. The loop in the presence
# (blue) and absence (red) of new SP approach produces radically different responses."
#
# dt = 50 ms for the loop and the estimator (one RLS update per step, 242 FIR taps of the
# nominal model's output y_n). The H∞ controller (Tustin) stays stable at 50 ms: the discrete
# closed loop has max |z| < 1 and margins GM 33.5 dB / PM 75.6° (37.2 dB / 76.1° at 10 ms).
# `no_sp` grows without bound; it is stopped (status `diverged`) once any loop signal exceeds
# the divergence bound, 100 (100× the unit step), and its trace is kept up to then.
# `ideal_sp` (grey, drawn first, under the blue curve) is the classical SP with the exact model
# and delay (eq. 3-2): the response the adaptive SP should reach; the RMS of y against it is
# the metric rms_vs_ideal_sp.
name: fig6_9
description: H∞ loop, τ = 10 s, without and with the adaptive Smith predictor (thesis Fig 6.9)
time: {dt: 0.05, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 10.0}
divergence: {bound: 100.0}
metrics: {reference_case: ideal_sp}
figure:
  kind: time
  signals: [y, smith/tau_hat]
  title: "Fig 6.9 — τ = 10 s, without and with the adaptive Smith predictor"
  colors: {ideal_sp: "0.6", no_sp: red, adaptive_sp: blue}
  labels:
    ideal_sp: "classical SP, exact τ (reference)"
    no_sp: "no SP"
    adaptive_sp: "adaptive SP (RLS, λ = 0.995, τ unknown)"
  focus: [adaptive_sp]   # blue; red (no SP) diverges: clipped, with where it went
fast:
  time: {t_end: 100}
cases:
  ideal_sp:
    compensators: [{type: smith}]
  no_sp: {}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, sample_time: 0.05, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/y_hat, smith/tau_hat, smith/y_n, smith/error]}
