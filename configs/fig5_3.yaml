# Thesis Fig 5.3: Nyquist diagram of the nominal loop L = P_n·K (H∞ controller of eq. 5-5),
# with its gain and phase margins (thesis: 38.5 dB, 76.1 deg).
name: fig5_3
description: Nyquist diagram of the nominal H∞ loop with its margins (thesis Fig 5.3)
time: {dt: 0.01, t_end: 30}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}          # backoff 0.13 % from the degenerate γ_opt (see docs)
reference: {type: step}
analysis: {margins: true, omega_min: 1.0e-3, omega_max: 1.0e4, n_omega: 4000}
figure:
  kind: nyquist
  title: "Fig 5.3 — Nyquist diagram of the nominal system"
  colors: {nominal: tab:blue}
  labels: {nominal: "nominal loop P_n·K"}
  xlim: [-2.5, 1.5]
  ylim: [-2.5, 2.5]
cases:
  nominal: {}
