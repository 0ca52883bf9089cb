# A case replacing a block's type gets a whole new block; one with the same type merges params.
time: {dt: 0.01, t_end: 40}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
delay: {type: constant, tau: 0.5}
cases:
  constant: {}
  longer: {delay: {tau: 1.5}}
  stepped:
    delay: {type: piecewise_constant, times: [0, 10, 20], values: [0.5, 2, 1]}
  ramped:
    delay: {type: piecewise_linear, times: [0, 30], values: [0, 5]}
  sinusoidal:
    delay: {type: sinusoidal, mean: 8, amplitude: 2, period: 80}
    output_delay: {type: constant, tau: 0.2}
