# Thesis Fig 5.4: "100 MC runs are executed with 10% uncertainty and the Nyquist diagrams are
# obtained". The nominal H∞ loop L = P·K of Fig 5.3 with P perturbed: every nonzero coefficient
# of eq. 5-1 (numerator and denominator, the monic leading 1 included) times (1 + δ),
# δ ~ U(−0.1, 0.1) independently. The thesis does not say which coefficients or which
# distribution; this is our reading. The controller is designed once, for the nominal plant,
# and kept for every sample (it is not redesigned per perturbed plant).
name: fig5_4
description: Nyquist diagrams of 100 Monte Carlo runs, plant coefficients ±10 % (thesis Fig 5.4)
time: {dt: 0.01, t_end: 30}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}          # backoff 0.13 % from the degenerate γ_opt (see README)
reference: {type: step}
analysis: {margins: true, omega_min: 1.0e-3, omega_max: 1.0e4, n_omega: 4000}
figure:
  kind: nyquist
  title: "Fig 5.4 — Nyquist diagrams of 100 MC runs, 10 % uncertainty"
  colors: {nominal: tab:blue}
  labels: {nominal: "P·K, P perturbed"}
  xlim: [-2.5, 1.5]
  ylim: [-2.5, 2.5]
sweep:
  kind: frequency
  n: 100
  seed: 54
  uncertainty: {relative: 0.1, distribution: uniform, coefficients: nonzero}
fast:
  sweep: {n: 20}
cases:
  nominal: {}
