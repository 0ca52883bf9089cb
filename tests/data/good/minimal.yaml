# The smallest valid scenario: everything else takes its default (one case, `main`).
time: {dt: 0.01, t_end: 5}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [2, 1], den: [1, 0]}
