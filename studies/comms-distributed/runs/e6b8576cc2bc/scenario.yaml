name: coupled-n4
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
domains: 25
deployment: admm
seed: 0
