# Full-order N = 2 (paper Sec. 5, Figs. 6 and 8): two 22-DOF agents in PyBullet carrying a bar.
name: full-n2
description: Two agents 1 m apart carrying a 0.5 kg bar, trotting 0.05 m per step over 50 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
step: [0.05, 0.0]     # per trot step, m (world frame)
domains: 50           # m_d
bars: {mass_kg: 0.5}  # unknown to the controllers
