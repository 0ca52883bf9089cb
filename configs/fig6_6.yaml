# Thesis Fig 6.6: step response of the H∞ loop with and without an input delay of 0.1 s.
# Caption: red and green curves show responses in the presence and absence of τ = 0.1 s.
name: fig6_6
description: H∞ loop, step reference, input delay τ = 0.1 s against no delay (thesis Fig 6.6)
time: {dt: 0.01, t_end: 30}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 0}
metrics: {reference_case: no_delay}
figure:
  kind: time
  signals: [y]
  title: "Fig 6.6 — closed-loop response, τ = 0.1 s"
  colors: {no_delay: green, tau0_1: red}
  labels: {no_delay: "no delay", tau0_1: "input delay τ = 0.1 s"}
  focus: [no_delay, tau0_1]
fast:
  time: {t_end: 15}
cases:
  no_delay: {}
  tau0_1: {delay: {tau: 0.1}}
