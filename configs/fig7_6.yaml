# Thesis Fig 7.6: τ = 10 s, d = sin t at the plant input, unit step — the adaptive SP alone (red)
# against the combined structure NMP-DOB + adaptive SP (blue), with the other combinations beside
# them. Caption: "Blue and red curves show system responses in the presence and absence of new
# control structure, respectively." Text: "when both designs are used in combination, the system
# exhibits better tracking performance".
#
# Two placements of the DOB (NMP-DOB: eq. 5-9 MP approximation, Q = 1/(0.1683 s + 1)², q_tau: auto):
#   `dob`         at the plant, inside the delay (Fig 5.6; what our prototype did);
#   `dob_delayed` on the controller side, as in Figs 1.6/7.1 (Kato et al.): d̂ = Q·Pm⁻¹·y −
#                 Q·e^(−sτ_m)·(u − d̂), subtracted before the delay; given τ_m = the case's 10 s.
#
# Measured (full run, 200 s; "swing" = half the peak-to-peak of y over the last 50 s):
#   adaptive_sp             diverges (8.5 s): "adaptive SP design alone is not sufficient";
#   dob                     diverges (≈128 s): the DOB does nothing for the delay (Fig 6.8);
#   dob_classical_sp        bounded, swing ±26.8 around the step (±32 from t = 20 s; prototype
#                           ±31.8). The same NMP-DOB without any delay (Fig 5.10) leaves ±34–37:
#                           the residual is the MP approximation's limit at 1 rad/s, not the delay;
#   dob_adaptive_sp         bounded only with λ = 0.999, P0 = 1e2: a transient to |y| ≈ 950
#                           (10–50 s), then swing ±27; its delay estimate τ̂ is wrong (0.05 s, or
#                           the bound 12 s) while d acts. λ = 0.995, P0 = 1e4 (dob_adaptive_sp_fast)
#                           diverges (≈19 s). A freeze (freeze_above 5 or 40) diverges; a dead zone
#                           of 30 stays bounded with τ̂ ≈ 6.5 s: neither restores the estimate;
#   dob_delayed_*           the controller-side DOB makes it WORSE at 1 rad/s: its estimate reaches
#                           the plant τ late, the plant sees d − Q·d(t − τ), |1 − Q(j)e^(−j10)| =
#                           1.77; with the classical SP: swing ±155; with the adaptive SP: diverges.
#                           It removes slow disturbances (a constant one exactly, tests).
# A ±27 swing around a unit step is BOUNDED, NOT TRACKING: no case here tracks the reference.
#
# Divergence bound 1e4 on every loop signal (y is ~±30 by design of the disturbance, u larger).
name: fig7_6
description: τ = 10 s, d = sin t — adaptive SP alone against NMP-DOB + adaptive SP, both DOB placements (thesis Fig 7.6)
time: {dt: 0.05, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 10.0}
disturbance: {type: sine, amplitude: 1.0, omega: 1.0}
divergence: {bound: 1.0e4}
figure:
  kind: time
  signals: [y]
  title: "Fig 7.6 — τ = 10 s, d = sin t: adaptive SP alone and with the NMP-DOB"
  colors:
    adaptive_sp: red
    dob_adaptive_sp: blue
    dob_adaptive_sp_fast: cyan
    dob_classical_sp: green
    dob: "0.6"
    dob_delayed_classical_sp: orange
    dob_delayed_adaptive_sp: purple
  focus: [dob_adaptive_sp, dob_classical_sp]   # the combined structures; diverged ones clipped
  panels:
    "every case": {}
    "the bounded ones, y averaged over one period of d (2π s): the offset from r":
      cases: [dob_classical_sp, dob_adaptive_sp]
      average: 6.283185307179586
      t_range: [60.0, 200.0]
  labels:   # DOB = the NMP-DOB (eq. 5-9)
    adaptive_sp: "adaptive SP alone"
    dob_adaptive_sp: "DOB (plant) + adaptive SP, λ = .999"
    dob_adaptive_sp_fast: "DOB (plant) + adapt. SP, λ = .995"
    dob_classical_sp: "DOB (plant) + classical SP"
    dob: "DOB (plant) alone"
    dob_delayed_classical_sp: "DOB (controller side) + classical SP"
    dob_delayed_adaptive_sp: "DOB (ctrl side) + adaptive SP"
fast:
  time: {t_end: 150}
cases:
  # drawn in this order: the thesis's red and blue last, on top
  dob_delayed_classical_sp:
    compensators: [{type: dob_delayed, approximation: "5-9"}, {type: smith}]
    record: {signals: [dob_delayed/d_hat]}
  dob_delayed_adaptive_sp:
    compensators:
      - {type: dob_delayed, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/tau_hat, dob_delayed/d_hat]}
  dob:
    compensators: [{type: dob, approximation: "5-9"}]
    record: {signals: [dob/d_hat]}
  dob_classical_sp:
    compensators: [{type: dob, approximation: "5-9"}, {type: smith}]
    record: {signals: [dob/d_hat]}
  dob_adaptive_sp_fast:
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.995, p0: 10000.0}
    record: {signals: [smith/tau_hat, dob/d_hat]}
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.995, p0: 100.0}
    record: {signals: [smith/tau_hat]}
  dob_adaptive_sp:
    compensators:
      - {type: dob, approximation: "5-9"}
      - {type: adaptive_smith, tau_max: 12.0, forgetting: 0.999, p0: 100.0}
    record: {signals: [smith/tau_hat, dob/d_hat]}
