# Thesis Fig 5.8: "100 MC runs are executed with 10% uncertainty" on the NMP-DOB's inner loop
# L_inner = P·Q/(Pm(1 − Q)) (eq. 5-10). The thesis does not say which pair it perturbs; we
# perturb the *real* plant P (every nonzero coefficient of eq. 5-1 times (1 + δ),
# δ ~ U(−0.1, 0.1)) and keep the DOB's nominal model Pm (eq. 5-1 with its RHP-zero factor
# replaced by the MP approximation 5-9) and its Q fixed at their nominal design: Q is the
# DOB's default, q_tau: auto, the smallest τ_Q keeping 6 dB of inner-loop gain margin with the
# nominal plant (designed once, not per sample). With P = Pm (Fig 5.7's reading) the inner loop
# is Q/(1 − Q) and no plant error could enter it.
name: fig5_8
description: Nyquist diagrams of the NMP-DOB inner loop for 100 plants ±10 % (thesis Fig 5.8)
time: {dt: 0.01, t_end: 1}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
compensators: [{type: dob, approximation: "5-9"}]
analysis: {loop: dob_inner, omega_min: 1.0e-3, omega_max: 1.0e3, n_omega: 4000}
figure:
  kind: nyquist
  title: "Fig 5.8 — NMP-DOB inner loop, 100 MC runs, 10 % uncertainty"
  colors: {real_plant: tab:orange}
  labels: {real_plant: "L_inner, real plant P perturbed"}
  response: "L_inner(jω)"
  view_radius: 3
  xlim: [-2.5, 1.5]
  ylim: [-2.5, 2.5]
sweep:
  kind: frequency
  n: 100
  seed: 58
  loop: dob_inner
  uncertainty: {relative: 0.1, distribution: uniform, coefficients: nonzero}
fast:
  sweep: {n: 20}
cases:
  real_plant: {}
