# The baselines the thesis argues against (ch. 2.2.3, 3.2, 6.1), measured at τ = 10 s on the
# loop of Fig 6.9 (Tower Trainer 60, H∞ controller, dt = 50 ms, unit step):
#
#   classical SP (Fig 3.1, eq. 3-1/3-2) — exact model and delay: the ideal response (eq. 3-2);
#       with the model delay off by ±10 % (11 s, 9 s) and ±50 % (15 s, 5 s): eq. 3-4;
#   CDOB (Figs 2.4–2.6, eq. 2-19, Q = 1/(0.1 s + 1)²) — with the exact plant inverse (the plant
#       is NMP: the observer is unstable, as the thesis says) and with the NMP-DOB's MP
#       approximation eq. 5-9 (stable for q_tau ≲ 0.5 s, but the approximation's DC error
#       P_n/Pm(0) = 1.193 leaves y at 1/(2 − 1.193) = 1.239);
#   adaptive SP (ch. 6) — no delay value, tau_max = 12 s.
#
# Where they break beyond the delay:
#   a plant gain off by ×1.2 (P = 1.2·P_m: the models' numerator is eq. 5-1's divided by 1.2, so
#       the H∞ controller stays the one designed for the plant, as in every other case) — the
#       classical SP still settles at 1 (the mismatch reaches the controller); the thesis's
#       adaptive SP settles at 1.2 (once ŷ ≈ y the controller sees r − y_n only); the
#       `identified_model` variant at 1 (its predictor correction has zero DC gain);
#   a step input disturbance d = 0.001 at t = 150 s — on this integrating plant the classical SP
#       keeps an offset k·d·τ at rest (k = 557.2/31.94 = 17.4, the integrator's gain: 0.174 at
#       τ = 10 s; not reached within the run, the H∞ loop's slowest poles are near −1e-4 rad/s,
#       and the model's own output ramps at k·d per second: over a long run it crosses the
#       divergence bound), and the adaptive SP's estimator, fitting y ≈ FIR(y_n) to data the
#       disturbance moved, is thrown off.
#
# Divergence bound 20 (20× the step): a case that passes it is stopped, status `diverged`. The
# bound applies to every loop signal; estimator outputs in their own units (smith/tau_hat, in s)
# are only checked for being finite.
name: sp_baselines
description: classical SP (exact, ±10 %, ±50 % delay), CDOB and the adaptive SP at τ = 10 s; gain error and input disturbance
time: {dt: 0.05, t_end: 300}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 10.0}
divergence: {bound: 20.0}
metrics: {reference_case: ideal_sp}
figure:
  kind: time
  signals: [y]
  title: "Delay compensators at τ = 10 s: where each holds and where it breaks"
  colors:   # per panel distinct; the exact classical SP (grey) is every panel's yardstick
    no_sp: red
    ideal_sp: "0.55"
    sp_tau_p10: orange
    sp_tau_m10: cyan
    sp_tau_p50: purple
    sp_tau_m50: green
    cdob_exact: red
    cdob_mp: purple
    adaptive_sp: blue
    gain_sp: orange
    gain_asp: red
    gain_variant: green
    dist_sp: orange
    dist_asp: blue
  panels:   # one family of baselines each
    "classical SP with its model delay τ_m off":
      cases: [no_sp, ideal_sp, sp_tau_p10, sp_tau_m10, sp_tau_p50, sp_tau_m50]
      focus: [ideal_sp, sp_tau_p10, sp_tau_m10, sp_tau_m50]
    "CDOB (Figs 2.4–2.6), exact and eq. 5-9 inverse":
      cases: [ideal_sp, cdob_exact, cdob_mp]
      focus: [ideal_sp, cdob_mp]
    "adaptive SP, and a plant gain off by ×1.2":
      cases: [ideal_sp, adaptive_sp, gain_sp, gain_asp, gain_variant]
      focus: [adaptive_sp, gain_sp, gain_asp, gain_variant]
    "a step input disturbance d = 0.001 from t = 150 s":
      cases: [ideal_sp, dist_sp, dist_asp]
      focus: [dist_sp, dist_asp]
  labels:
    no_sp: "no SP"
    ideal_sp: "SP, exact τ_m = 10 s"
    sp_tau_p10: "SP, τ_m = 11 s"
    sp_tau_m10: "SP, τ_m = 9 s"
    sp_tau_p50: "SP, τ_m = 15 s"
    sp_tau_m50: "SP, τ_m = 5 s"
    cdob_exact: "CDOB, exact inverse"
    cdob_mp: "CDOB, eq. 5-9 inverse"
    adaptive_sp: "adaptive SP"
    gain_sp: "gain ×1.2: SP"
    gain_asp: "gain ×1.2: adaptive SP"
    gain_variant: "gain ×1.2: adaptive SP, identified-model variant"
    dist_sp: "d at 150 s: SP"
    dist_asp: "d at 150 s: adaptive SP"
fast:
  time: {t_end: 200}
cases:
  no_sp: {}
  ideal_sp:
    compensators: [{type: smith}]
  sp_tau_p10:
    compensators: [{type: smith, tau: 11.0}]
  sp_tau_m10:
    compensators: [{type: smith, tau: 9.0}]
  sp_tau_p50:
    compensators: [{type: smith, tau: 15.0}]
  sp_tau_m50:
    compensators: [{type: smith, tau: 5.0}]
  cdob_exact:
    compensators: [{type: cdob, inverse: exact, q_tau: 0.1}]
  cdob_mp:
    compensators: [{type: cdob, inverse: mp_approx, approximation: "5-9", q_tau: 0.1}]
  adaptive_sp:
    compensators: [{type: adaptive_smith, tau_max: 12.0}]
    record: {signals: [smith/y_hat, smith/tau_hat]}
  gain_sp:
    compensators:
      - type: smith
        model: {type: tf, num: [-28.466666666666665, -120.33333333333333, 5872.5, 464.3333333333333], den: [1.0, 13.18, 95.93, 14.61, 31.94, 0.0]}
  gain_asp:
    compensators:
      - type: adaptive_smith
        model: {type: tf, num: [-28.466666666666665, -120.33333333333333, 5872.5, 464.3333333333333], den: [1.0, 13.18, 95.93, 14.61, 31.94, 0.0]}
        tau_max: 12.0
    record: {signals: [smith/y_hat, smith/tau_hat]}
  gain_variant:
    compensators:
      - type: adaptive_smith
        model: {type: tf, num: [-28.466666666666665, -120.33333333333333, 5872.5, 464.3333333333333], den: [1.0, 13.18, 95.93, 14.61, 31.94, 0.0]}
        tau_max: 12.0
        variant: identified_model
        prior: 12.0
    record: {signals: [smith/y_hat, smith/tau_hat, smith/y_gain]}
  dist_sp:
    disturbance: {type: step, amplitude: 0.001, t0: 150.0}
    compensators: [{type: smith}]
  dist_asp:
    disturbance: {type: step, amplitude: 0.001, t0: 150.0}
    compensators: [{type: adaptive_smith, tau_max: 12.0}]
    record: {signals: [smith/y_hat, smith/tau_hat]}
