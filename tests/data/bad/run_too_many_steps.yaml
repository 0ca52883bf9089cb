time:
  dt: 1.0e-9
  t_end: 100
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
