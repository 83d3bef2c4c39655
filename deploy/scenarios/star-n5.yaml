# A star (N = 5, a tree): a hub agent and four spokes of 1 m bars.
name: star-n5
description: A hub agent joined by 1 m bars to four others around it, trotting forward 0.04 m per step over 20 domains.
agents:
  - {start: [0.0, 0.0], phase: 1}
  - {start: [1.0, 0.0]}
  - {start: [0.0, 1.0]}
  - {start: [-1.0, 0.0]}
  - {start: [0.0, -1.0]}
graph: [[1, 2], [1, 3], [1, 4], [1, 5]]
step: [0.04, 0.0]     # step length per trot step, m
domains: 20           # m_d
