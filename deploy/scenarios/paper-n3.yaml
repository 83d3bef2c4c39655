# The paper's reduced-order N = 3 scenario (Sec. 5, Fig. 5(c)-(e)).
name: paper-n3
description: Three agents on a bent line trotting forward 0.03 m per step over 20 domains.
agents:
  - {start: [0.2, 1.0]}
  - {start: [0.0, 0.0]}
  - {start: [-0.5, -1.0]}
step: [0.03, 0.0]     # step length per trot step, m
domains: 20           # m_d
