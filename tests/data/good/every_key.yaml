# Every top-level key set once.
name: every_key
description: all keys, all families
time:
  dt: 0.005
  t_end: 20
seed: 7
plant: {type: zpk, zeros: [12.449088], poles: [-1, [-0.5, 2]], gain: -3}
controller: {type: ss, A: [[-1]], B: [[1]], C: [[0.5]], D: [[0.1]], discretization: tustin}
reference:
  type: sum
  terms:
    - {type: step, amplitude: 1, t0: 1}
    - {type: sine, amplitude: 0.1, omega: 0.5}
delay: {type: sinusoidal, mean: 2, amplitude: 1, period: 8}
output_delay: {type: piecewise_linear, times: [0, 10], values: [0, 0.5]}
disturbance: {type: square, amplitude: 0.2, period: 5, t0: 2}
output_disturbance: {type: ramp, slope: 0.01, t0: 5, max: 0.05}
noise: {type: uniform, amplitude: 1.0e-3, hold: 0.01}
saturation: {type: saturation, lower: -5, upper: 5}
compensators: []
record: {signals: [t, r, u, y, y_meas], every: 2}
divergence: {bound: 1e6}
analysis: {margins: false, omega_min: 1.0e-3, omega_max: 100, n_omega: 500}
metrics: {reference_case: nominal, band: 0.05}
figure: {kind: bode, ylim: [-40, 40], title: null, colors: {nominal: "#1f77b4", noisy: tab:orange}}
sweep: {kind: time, n: 4, seed: 3, parameters: {delay.mean: {dist: uniform, low: 1, high: 3}}}
fast:
  time: {t_end: 12}
cases:
  nominal:
    noise: null
  noisy:
    seed: 8
    noise: {type: gaussian, std: 2.0e-3}
