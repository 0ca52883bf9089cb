# Thesis Fig 7.6: τ = 10 s, d = sin t at the plant input, unit step — the adaptive SP alone (red)
# against the combined structure NMP-DOB + adaptive SP (blue), with the baselines a reader needs
# beside them. Caption: "Blue and red curves show system responses in the presence and absence of
# new control structure, respectively." Text: "when both designs are used in combination, the
# system exhibits better tracking performance".
#
# Like for like: every adaptive SP here uses the combined case's estimator settings (λ = 0.999,
# P0 = 1e2, τ_max = 12 s) except `dob_adaptive_sp_ch6`, the combined structure at the ch. 6
# settings (λ = 0.995, Fig 6.9). Every case runs 200 s (20 delays) with a divergence bound of 1e8
# on every loop signal, so a case stops only when it grows without bound.
#
# Two placements of the DOB (NMP-DOB: eq. 5-9 MP approximation, Q = 1/(0.1683 s + 1)², q_tau: auto):
#   `dob…`         at the plant, inside the delay (Fig 5.6);
#   `dob_delayed…` on the controller side, as in Figs 1.6/7.1 (Kato et al.): d̂ = Q·Pm⁻¹·y −
#                  Q·e^(−sτ_m)·(u − d̂), subtracted before the delay; given τ_m = the case's 10 s.
#
# Measured (200 s; "swing" = half the peak-to-peak of y over the last 50 s):
#   adaptive_sp            transient to |y| ≈ 1.4e5, then τ̂ = 10 s and ±89.2 (= classical_sp's);
#   classical_sp           ±89.2 around 1: an SP, exact or adaptive, does nothing against d;
#   dob                    grows without bound: the DOB does nothing for the delay (Fig 6.8);
#   dob_classical_sp       ±26.8 around 1;
#   dob_adaptive_sp        peak |y| ≈ 950, then ±27 around 0.838 (= A(0)/N_P(0) of eq. 5-9); τ̂
#                          sits at a bound (0.05 or 12 s) while d acts — without d it finds 10 s;
#   dob_adaptive_sp_ch6    ±56 around −12;
#   dob_adaptive_sp_undisturbed  the control case without d: τ̂ = 10 s, y → 0.838;
#   dob_delayed_*          the controller-side DOB is worse at 1 rad/s (its estimate reaches the
#                          plant τ late: |1 − Q(j)e^(−j10)| = 1.77): ±155 (classical SP), ±186
#                          after a 1.4e5 transient (adaptive SP).
# The DOB's residual at 1 rad/s is its Q bandwidth (docs/methods/nmp_dob.md): it leaves 0.276 of
# what the loop without it does. A ±27 swing around a unit step is BOUNDED, NOT TRACKING.
name: fig7_6
description: τ = 10 s, d = sin t — adaptive SP alone against NMP-DOB + adaptive SP, both DOB placements (thesis Fig 7.6)
time: {dt: 0.05, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 10.0}
disturbance: {type: sine, amplitude: 1.0, omega: 1.0}
divergence: {bound: 1.0e8}
figure:
  kind: time
  signals: [y]
  title: "Fig 7.6 — τ = 10 s, d = sin t: adaptive SP alone and with the NMP-DOB"
  colors:
    adaptive_sp: red
    dob_adaptive_sp: blue
    dob_adaptive_sp_ch6: cyan
    dob_adaptive_sp_undisturbed: "0.3"
    classical_sp: yellow
    dob_classical_sp: green
    dob: "0.6"
    dob_delayed_classical_sp: orange
    dob_delayed_adaptive_sp: purple
  focus: [dob_adaptive_sp]   # the combined structure (blue); the others clipped
  panels:
    "the thesis's comparison: the adaptive SP alone (red) and with the NMP-DOB (blue)":
      cases: [adaptive_sp, dob_adaptive_sp]
      focus: [dob_adaptive_sp]
    "the baselines: the exact SP without and with the DOB, the DOB alone, the ch. 6 settings":
      cases: [dob, classical_sp, dob_adaptive_sp_ch6, dob_classical_sp]
      focus: [classical_sp, dob_classical_sp, dob_adaptive_sp_ch6]
    "the DOB on the controller side (Figs 1.6/7.1), against the DOB at the plant":
      cases: [dob_delayed_classical_sp, dob_delayed_adaptive_sp, dob_classical_sp]
      focus: [dob_delayed_classical_sp, dob_classical_sp]
    "y averaged over one period of d (2π s): the offset from r":
      cases: [dob_classical_sp, dob_adaptive_sp, dob_adaptive_sp_undisturbed]
      focus: [dob_classical_sp, dob_adaptive_sp, dob_adaptive_sp_undisturbed]
      average: 6.283185307179586
      t_range: [60.0, 200.0]
  labels:   # DOB = the NMP-DOB (eq. 5-9)
    adaptive_sp: "adaptive SP alone, λ = .999"
    dob_adaptive_sp: "DOB (plant) + adaptive SP, λ = .999"
    dob_adaptive_sp_ch6: "DOB (plant) + adapt. SP, λ = .995 (ch. 6)"
    dob_adaptive_sp_undisturbed: "DOB + adaptive SP, no d"
    classical_sp: "classical SP alone"
    dob_classical_sp: "DOB (plant) + classical SP"
    dob: "DOB (plant) alone"
    dob_delayed_classical_sp: "DOB (controller side) + classical SP"
    dob_delayed_adaptive_sp: "DOB (ctrl side) + adaptive SP"
cases:
  # drawn in this order: the thesis's red and blue last, on top
  dob:
    compensators: [{type: dob, approximation: "5-9"}]
    record: {signals: [dob/d_hat]}
  dob_delayed_classical_sp:
    compensators: [{type: dob_delayed, approximation: "5-9"}, {type: smith}]
    record: {signals: [dob_delayed/d_hat]}
  dob_delayed_adaptive_sp:
    compensators:
      - {type: dob_delayed, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/tau_hat, dob_delayed/d_hat]}
  classical_sp:
    compensators: [{type: smith}]
  dob_classical_sp:
    compensators: [{type: dob, approximation: "5-9"}, {type: smith}]
    record: {signals: [dob/d_hat]}
  dob_adaptive_sp_ch6:
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/tau_hat, dob/d_hat]}
  dob_adaptive_sp_undisturbed:   # the control case: the same structure without d
    disturbance: null
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/tau_hat, dob/d_hat]}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/tau_hat]}
  dob_adaptive_sp:
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/tau_hat, dob/d_hat]}
