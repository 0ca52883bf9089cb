# Thesis Fig 5.10: the same disturbances, without (red) and with (blue) the NMP-DOB.
# NMP-DOB: eq. 5-9 approximation, Q = 1/(τ_Q s + 1)², τ_Q the smallest keeping 6 dB of
# inner-loop gain margin with the real plant (q_tau: auto); Q discretised with Tustin.
name: fig5_10
description: H∞ loop under d = sin t and noise, without and with the NMP-DOB (thesis Fig 5.10)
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
  title: "Fig 5.10 — closed-loop responses without and with the NMP-DOB"
  colors: {nominal: green, controller: red, dob: blue}
  labels: {nominal: "nominal: no disturbance, no DOB", controller: "d = sin t and noise, no DOB",
           dob: "d = sin t and noise, with the NMP-DOB"}
  focus: [controller, dob]
  panels:
    "without (red) and with (blue) the NMP-DOB, beside the nominal response": [nominal, controller, dob]
    "the nominal response at its own scale": [nominal]
fast:
  time: {t_end: 30}
cases:
  nominal: {disturbance: null, noise: null}
  controller: {}
  dob:
    compensators: [{type: dob, approximation: "5-9"}]
    record: {signals: [dob/d_hat]}
