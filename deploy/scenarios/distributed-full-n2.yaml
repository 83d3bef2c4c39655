# Full-order N = 2, distributed (issue 14): full-n2.yaml with no supervisor; each agent plans its own COPs
# with its one-step-delay local QP from its own measured COM and its neighbours' predictions.
name: distributed-full-n2
description: Two agents 1 m apart carrying a 0.5 kg bar, trotting 0.05 m per step over 50 domains; each agent plans its own COPs (one-step delay).
world: pybullet
deployment: distributed
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
step: [0.05, 0.0]     # per trot step, m (world frame)
domains: 50           # m_d
bars: {mass_kg: 0.5}  # unknown to the controllers
