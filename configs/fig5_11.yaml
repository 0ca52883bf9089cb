# Thesis Fig 5.11: inverse systems built from the original (eq. 5-13) and the modified (eq. 5-14)
# MP approximations of the test plant (5-12) N/D = (−s + 25)/(s² + 15s + 50) of ref. [2].
# The thesis does not say which input or Q it used. Our choice: a unit step reference fed
# open loop through Q·Pm⁻¹ (Q = 1/(0.05s + 1)², the relative degree of Pm is 1) into the
# plant, so y ≈ Q·r where the approximation is good. (5-13)'s DC gain is −2.94 against N_P(0) =
# −25, so its inverse leaves y(∞) = 25/2.94 ≈ 8.5; (5-14) matches N_P(0).
# `optimised` runs our optimiser in the same setting — N_P = s − 25, the modified cost under our
# default reading (x_amp = exp(−10ω), x_phase = 10, ω ∈ [0, 25]), degrees 2/1, non-causal
# (|n₂| ≥ 0.1) with numerator damping ≥ 0.75 as for eq. 5-9 — to see whether it reproduces (5-14).
name: fig5_11
description: Inverse systems from MP approximations (5-13) and (5-14) on the plant (5-12) (Fig 5.11)
time: {dt: 0.001, t_end: 30}
plant: {type: tf, num: [-1, 25], den: [1, 15, 50]}
controller:
  type: mp_inverse
  plant: {type: tf, num: [-1, 25], den: [1, 15, 50]}
  approximation: "5-13"
  q_tau: 0.05
  q_order: 2
compensators: [{type: open_loop}]
reference: {type: step}
analysis: {margins: false}
figure:
  kind: time
  signals: [y, u]
  title: "Fig 5.11 — inverse systems from the original (5-13) and modified (5-14) solutions"
  colors: {original: red, modified: blue, optimised: green}
  labels: {original: "original cost (5-13)", modified: "modified cost (5-14)",
           optimised: "our optimum of the modified cost (5-7)"}
  focus: [original, modified]
cases:
  original: {}
  modified: {controller: {approximation: "5-14"}}
  optimised:    # our optimiser run in the setting of (5-12): does it reproduce (5-14)?
    controller:
      approximation: optimise
      optimise: {min_leading: 0.1, min_damping: 0.75}
