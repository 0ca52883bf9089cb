time: {dt: 0.01, t_end: 10}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
fast:
  cases:
    tau01: {time: {t_end: 5}}
cases:
  no_delay: {}
  tau0_1: {delay: {tau: 0.1}}
