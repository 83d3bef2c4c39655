name: turn-full-n3
description: Three agents 1 m apart turning 0.2 rad in place about the centre agent
  with two 0.5 kg bars, 20 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
  step:
  - 0.0116864
  - 0.0011726
- start:
  - 0.0
  - 1.0
  step:
  - 0.0
  - 0.0
- start:
  - 0.0
  - 2.0
  step:
  - -0.0116864
  - -0.0011726
step:
- 0.0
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
deployment: distributed
controller: supervisory
mpc:
  link_hold: 0.0
wbc:
  arm: locked
seed: 0
