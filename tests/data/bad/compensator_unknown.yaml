time: {dt: 0.01, t_end: 10}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
compensators:
  - {type: dobb}
