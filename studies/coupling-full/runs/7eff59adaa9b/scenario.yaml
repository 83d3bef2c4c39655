name: heavy-full-n4
description: 4 agents in a row carrying 3 bars of 4.5 kg, 0.04 m per step over 20
  domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
- start:
  - 0.0
  - 1.0
- start:
  - 0.0
  - 2.0
- start:
  - 0.0
  - 3.0
step:
- 0.04
- 0.0
domains: 12
bars:
  mass_kg: 4.5
terrain:
  heights_cm:
  - -1.0
  - 1.0
  cell_m: 0.05
  start_x: 0.35
  kind: flat
controller: supervisory
mpc:
  link_hold: 0.0
wbc:
  arm: locked
seed: 0
