name: distributed-full-n3
description: Three agents on a bent line carrying two 0.5 kg bars, trotting 0.03 m
  per step over 50 domains; each agent plans its own COPs (one-step delay).
world: pybullet
deployment: admm
agents:
- start:
  - 0.2
  - 1.0
- start:
  - 0.0
  - 0.0
- start:
  - -0.5
  - -1.0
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
