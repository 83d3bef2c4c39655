name: corner-full-n3
description: "Three agents with two 0.5 kg bars walk 0.2 m forward, then turn 90\xB0\
  \ and walk 0.16 m left (12 domains)."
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
step:
- 0.04
- 0.0
turns:
- domain: 7
  step:
  - 0.0
  - 0.04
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
