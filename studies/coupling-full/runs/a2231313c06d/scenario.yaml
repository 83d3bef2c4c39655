name: coupled-full-n4
description: Four agents in a zig-zag with alternating trot phases carrying three
  0.5 kg bars, 0.04 m per step over 20 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
  phase: 0
- start:
  - 0.3
  - 1.0
  phase: 1
- start:
  - 0.0
  - 2.0
  phase: 0
- start:
  - 0.3
  - 3.0
  phase: 1
step:
- 0.04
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
  arm: stiff
seed: 0
