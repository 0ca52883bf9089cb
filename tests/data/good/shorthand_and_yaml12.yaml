# Bare block names, YAML 1.2 scalars (1e6 is a number; no/on are plain strings, here case
# names), explicit core tags that only restate plain data, and a dotted case-less scenario name.
name: shorthand.yaml12
time: {dt: 1e-2, t_end: !!float 10}
plant: tower_trainer_60
controller: {type: tf, num: [1], den: [1]}
reference: step
divergence: {bound: 1e6}
description: !!str 2020-01-01
cases:
  no:
  on: {reference: {amplitude: 2}}
  yes: {reference: sine}
