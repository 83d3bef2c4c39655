name: paper-n2
description: Two agents 1 m apart trotting forward 0.05 m per step over 20 domains.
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
domains: 20
deployment: distributed
seed: 3
