# Why the NMP-DOB exists (thesis ch. 2.2.1, eq. 2-6): the classical DOB inverts the nominal
# plant itself; on the Tower Trainer 60 its RHP zero (12.449 rad/s) becomes an unstable pole of
# Q·Pm⁻¹ and of the DOB's inner loop, whatever Q is. The NMP-DOB (eq. 5-9) with the same Q is
# stable. Same disturbances as Fig 5.10.
name: dob_classical
description: Classical DOB against NMP-DOB on the NMP plant (eq. 2-6 motivation)
time: {dt: 0.01, t_end: 20}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
reference: {type: step}
disturbance: {type: sine, amplitude: 1.0, omega: 1.0}
noise: {type: uniform, amplitude: 1.0e-3, hold: 0.01}
divergence: {bound: 1.0e3}
# recording is passive: d̂ is stored for the figure, no number of the run changes
record: {signals: [dob/d_hat]}
figure:
  kind: time
  signals: [y, dob/d_hat]
  title: "Classical DOB (exact inverse) vs NMP-DOB on the NMP plant, Q = 1/(0.2s + 1)²"
  colors: {classical_dob: red, nmp_dob: blue}
  labels: {classical_dob: "classical DOB (exact inverse Pm⁻¹)", nmp_dob: "NMP-DOB (eq. 5-9)"}
  focus: [nmp_dob]
  panels:
    "the whole run": {}
    "the first 1.5 s: the classical DOB's d̂ runs away (unstable inner loop)":
      signals: [dob/d_hat]
      focus: [classical_dob]
      t_range: [0.0, 1.5]
cases:
  classical_dob: {compensators: [{type: dob, inverse: exact, q_tau: 0.2}]}
  nmp_dob: {compensators: [{type: dob, approximation: "5-9", q_tau: 0.2}]}
