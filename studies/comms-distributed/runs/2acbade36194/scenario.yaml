name: ring-n6
description: Six agents on a regular hexagon of 1 m bars, alternating gait phases,
  trotting forward 0.04 m per step.
agents:
- start:
  - 1.0
  - 0.0
- start:
  - 0.5
  - 0.8660254037844386
  phase: 1
- start:
  - -0.5
  - 0.8660254037844386
- start:
  - -1.0
  - 0.0
  phase: 1
- start:
  - -0.5
  - -0.8660254037844386
- start:
  - 0.5
  - -0.8660254037844386
  phase: 1
graph:
- - 1
  - 2
- - 2
  - 3
- - 3
  - 4
- - 4
  - 5
- - 5
  - 6
- - 6
  - 1
step:
- 0.04
- 0.0
domains: 20
deployment: distributed
seed: 4
