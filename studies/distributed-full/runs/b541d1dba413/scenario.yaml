name: triangle-full-n3
description: Three agents on an equilateral triangle of 1 m sides carrying a frame
  of three 0.5 kg bars, trotting 0.03 m per step over 50 domains; each agent plans
  its own COPs with its neighbours' predictions.
world: pybullet
deployment: admm
agents:
- start:
  - 0.0
  - 0.0
- start:
  - 0.0
  - 1.0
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
- 0.03
- 0.0
domains: 50
bars:
  mass_kg: 0.5
mpc:
  admm_event_samples: 1
  admm_dual_carry: 1
seed: 0
