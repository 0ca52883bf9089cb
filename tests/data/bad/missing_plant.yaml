time: {dt: 0.01, t_end: 10}
controller: {type: tf, num: [1], den: [1]}
