# Thesis Fig 5.7: Nyquist diagram of the NMP-DOB's inner loop L_inner = P·Q/(Pm(1 − Q))
# (eq. 5-10). The thesis examines it "with the nominal system" (P = Pm: the trivial Q/(1 − Q),
# GM ∞); we also draw it with the real NMP plant, where the margin is what limits τ_Q.
# Q = 1/(τ_Q s + 1)², τ_Q chosen as the smallest keeping 6 dB of inner-loop gain margin with
# the real plant (q_tau: auto).
name: fig5_7
description: Nyquist of the NMP-DOB inner loop, nominal model and real plant (Fig 5.7)
time: {dt: 0.01, t_end: 1}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
compensators: [{type: dob, approximation: "5-9"}]
analysis: {omega_min: 1.0e-3, omega_max: 1.0e3, n_omega: 4000}
figure:
  kind: nyquist
  title: "Fig 5.7 — Nyquist diagram of the NMP-DOB inner loop"
  colors: {nominal_model: tab:blue, real_plant: tab:red}
  labels: {nominal_model: "P = Pm (thesis)", real_plant: "real NMP plant"}
  response: "L_inner(jω)"
  view_radius: 3
  xlim: [-2.5, 1.5]
  ylim: [-2.5, 2.5]
cases:
  nominal_model: {analysis: {loop: dob_inner_nominal}}
  real_plant: {analysis: {loop: dob_inner}}
