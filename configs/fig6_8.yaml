# Thesis Fig 6.8: with an input delay of 10 s the H∞ loop loses stability.
# Caption: red and green curves show responses in the presence and absence of τ = 10 s.
# The delayed loop grows without bound; it is stopped (status `diverged`) once |signal| passes
# the divergence bound below, and its trace is kept up to that time.
name: fig6_8
description: H∞ loop, step reference, input delay τ = 10 s against no delay (thesis Fig 6.8)
time: {dt: 0.01, t_end: 200}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
delay: {type: constant, tau: 0}
divergence: {bound: 1.0e3}
metrics: {reference_case: no_delay}
figure:
  kind: time
  signals: [y, u]
  title: "Fig 6.8 — closed-loop response, τ = 10 s"
  colors: {no_delay: green, tau10: red}
  labels: {no_delay: "no delay", tau10: "input delay τ = 10 s"}
  focus: [no_delay]   # the delayed loop diverges: clipped, with where it went
fast:
  time: {t_end: 150}
cases:
  no_delay: {}
  tau10: {delay: {tau: 10.0}}
