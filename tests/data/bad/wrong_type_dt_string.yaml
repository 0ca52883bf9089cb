time:
  dt: "fast"
  t_end: 10
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
