name: triangle-n3
description: Three agents on an equilateral triangle of 1 m bars trotting forward
  0.04 m per step over 20 domains.
agents:
- start:
  - 0.0
  - 0.0
- start:
  - 0.0
  - 1.0
  phase: 1
- start:
  - 0.8660254037844386
  - 0.5
graph:
- - 1
  - 2
- - 2
  - 3
- - 3
  - 1
step:
- 0.04
- 0.0
domains: 20
deployment: admm
seed: 4
