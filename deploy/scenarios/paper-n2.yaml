# The paper's reduced-order N = 2 scenario (Sec. 5, Fig. 5(a)-(b)).
name: paper-n2
description: Two agents 1 m apart trotting forward 0.05 m per step over 20 domains.
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
step: [0.05, 0.0]     # step length per trot step, m (world frame)
domains: 20           # m_d, including the start and stop domains
