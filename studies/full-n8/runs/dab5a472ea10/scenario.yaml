name: full-n8
description: Eight agents in a row carrying seven 0.5 kg bars, trotting 0.03 m per
  step over 50 domains.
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
- start:
  - 0.0
  - 4.0
- start:
  - 0.0
  - 5.0
- start:
  - 0.0
  - 6.0
- start:
  - 0.0
  - 7.0
step:
- 0.03
- 0.0
domains: 50
bars:
  mass_kg: 0.5
deployment: distributed
seed: 0
