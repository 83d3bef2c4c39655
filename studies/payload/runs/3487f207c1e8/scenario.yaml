name: full-n4
description: Four agents in a row carrying three 0.5 kg bars, trotting 0.03 m per
  step over 50 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
  payload_kg: 30.0
- start:
  - 0.0
  - 1.0
  payload_kg: 30.0
- start:
  - 0.0
  - 2.0
  payload_kg: 30.0
- start:
  - 0.0
  - 3.0
  payload_kg: 30.0
step:
- 0.03
- 0.0
domains: 50
bars:
  mass_kg: 0.5
controller: individual
seed: 0
