name: coupled-full-steps-n3
description: A turning chain of three agents (unequal steps) carrying two 0.5 kg bars
  over 20 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
  step:
  - 0.035294
  - 0.0
- start:
  - 0.0
  - 1.0
  step:
  - 0.026504
  - -0.000661
- start:
  - 0.0
  - 2.0
  step:
  - 0.017713
  - -0.001321
step:
- 0.035294
- 0.0
domains: 12
bars:
  mass_kg: 0.5
terrain:
  heights_cm:
  - -1.0
  - 1.0
  cell_m: 0.05
  start_x: 0.35
  kind: flat
controller: supervisory
mpc:
  link_hold: 5.0
wbc:
  arm: locked
seed: 0
