time:
  dt: 0.01
  t_end: true
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
