# Thesis Fig 5.5: Bode diagrams of the RHP-zero polynomial N_P = s − 12.449088 (blue), its MP
# approximation (eq. 5-9, red) and the mirrored polynomial −s − 12.449088 (orange).
# Each case selects one analysed "loop" the NMP-DOB records (dob_np, dob_approx, dob_mirrored);
# the short simulation alongside is incidental. `ours` draws our constrained optimum instead.
name: fig5_5
description: Bode of N_P, its MP approximation (eq. 5-9) and the mirrored polynomial (Fig 5.5)
time: {dt: 0.01, t_end: 1}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
compensators: [{type: dob, approximation: "5-9", q_tau: 0.2}]
analysis: {omega_min: 1.0e-2, omega_max: 1.0e2, n_omega: 800}
figure:
  kind: bode
  title: "Fig 5.5 — N_P, MP approximation (eq. 5-9) and mirrored polynomial"
  colors: {nmp: tab:blue, approx: tab:red, mirrored: tab:orange, ours: tab:purple}
  labels: {nmp: "N_P = s − 12.449", approx: "MP approximation (5-9)",
           mirrored: "−s − 12.449 (mirrored)", ours: "our optimum (non-causal constraint)"}
  response: "N(jω)"     # polynomials and their approximations, not loop gains
  loop: false
  marks: {"RHP zero, 12.449 rad/s": 12.449088}
cases:
  nmp: {analysis: {loop: dob_np}}
  approx: {analysis: {loop: dob_approx}}
  mirrored: {analysis: {loop: dob_mirrored}}
  ours:
    analysis: {loop: dob_approx}
    compensators:
      - type: dob
        approximation: optimise
        optimise: {min_leading: 0.1, min_damping: 0.75}
        q_tau: 0.2
