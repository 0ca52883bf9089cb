# Cases compared on the same inputs, with a fast mode for CI (like configs/fig6_*.yaml, on a
# small plant so that nothing here needs an H∞ design).
name: thesis_style
description: step response with and without an input delay
time: {dt: 0.01, t_end: 30}
plant: {type: tf, num: [1], den: [1, 2, 1]}
controller: {type: tf, num: [1, 0.5], den: [1, 0]}
reference: {type: step}
delay: {type: constant, tau: 0}
divergence: {bound: 1.0e3}
metrics: {reference_case: no_delay}
figure:
  kind: time
  signals: [y, u]
  title: "closed-loop response, τ = 2 s"
  colors: {no_delay: green, tau2: red}
fast:
  time: {t_end: 10}
  cases:
    tau2: {delay: {tau: 1}}
cases:
  no_delay: {}
  tau2: {delay: {tau: 2}}
