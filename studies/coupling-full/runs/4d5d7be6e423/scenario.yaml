name: coupled-full-phase-n2
description: Two agents 1 m apart on opposite trot diagonals carrying a 0.5 kg bar,
  0.05 m per step over 20 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
  phase: 0
- start:
  - 0.0
  - 1.0
  phase: 1
step:
- 0.05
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
  agreement_weight: 1000.0
wbc:
  arm: compliant
seed: 0
