name: full-n2
description: Two agents 1 m apart carrying a 0.5 kg bar, trotting 0.05 m per step
  over 50 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
- start:
  - 0.0
  - 1.0
step:
- 0.05
- 0.0
domains: 50
bars:
  mass_kg: 0.5
deployment: admm
seed: 0
