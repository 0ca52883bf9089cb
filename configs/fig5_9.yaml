# Thesis Fig 5.9: H∞ loop without a DOB, with and without the disturbances of ch. 5.4:
# r = step, d = sin t at the plant input, σ ~ U(±1e-3) measurement noise (held 10 ms).
# Caption: red and green curves show the responses in the presence and absence of disturbances.
name: fig5_9
description: H∞ loop, with and without d = sin t and σ ~ U(±1e-3) (thesis Fig 5.9)
time: {dt: 0.01, t_end: 100}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
disturbance: {type: sine, amplitude: 1.0, omega: 1.0}
noise: {type: uniform, amplitude: 1.0e-3, hold: 0.01}
metrics: {reference_case: nominal}
figure:
  kind: time
  signals: [y]
  title: "Fig 5.9 — closed-loop responses with and without disturbances"
  colors: {nominal: green, controller: red}
  labels: {nominal: "without disturbances", controller: "with d = sin t and noise σ"}
  focus: [controller]
  panels:
    "with (red) and without (green) the disturbances": [nominal, controller]
    "without them, at the scale of the unit step": [nominal]
fast:
  time: {t_end: 30}
cases:
  nominal: {disturbance: null, noise: null}
  controller: {}
