name: star-n5
description: A hub agent joined by 1 m bars to four others around it, trotting forward
  0.04 m per step over 20 domains.
agents:
- start:
  - 0.0
  - 0.0
  phase: 1
- start:
  - 1.0
  - 0.0
- start:
  - 0.0
  - 1.0
- start:
  - -1.0
  - 0.0
- start:
  - 0.0
  - -1.0
graph:
- - 1
  - 2
- - 1
  - 3
- - 1
  - 4
- - 1
  - 5
step:
- 0.04
- 0.0
domains: 20
deployment: distributed
seed: 3
