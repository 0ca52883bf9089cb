time: {dt: 0.01, t_end: 10}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
delay: {type: constant, tau: 0}
cases:
  no_delay: {}
  tau10:
    delay: {tau: 10}
