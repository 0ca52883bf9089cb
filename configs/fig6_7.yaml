# Thesis Fig 6.7: step response of the H∞ loop with and without an input delay of 1 s.
# Caption: red and green curves show responses in the presence and absence of τ = 1 s.
name: fig6_7
description: H∞ loop, step reference, input delay τ = 1 s against no delay (thesis Fig 6.7)
time: {dt: 0.01, t_end: 60}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 0}
metrics: {reference_case: no_delay}
figure:
  kind: time
  signals: [y]
  title: "Fig 6.7 — closed-loop response, τ = 1 s"
  colors: {no_delay: green, tau1: red}
  labels: {no_delay: "no delay", tau1: "input delay τ = 1 s"}
  focus: [no_delay, tau1]
fast:
  time: {t_end: 20}
cases:
  no_delay: {}
  tau1: {delay: {tau: 1.0}}
