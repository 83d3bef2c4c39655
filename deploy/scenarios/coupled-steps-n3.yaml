# Loads the coupling: unequal steps. The chain of three agents (1 m apart along y) walks
# forward 0.6 m while turning by 0.15 rad about agent 1, so every agent has its own step
# vector (its displacement / (m_d - 3)). The targets keep the mutual distances, so they are
# reachable together; the straight-line references between them are not (mid-way they would
# shorten the bars by ~3 mm), so the interaction forces must bend the paths.
name: coupled-steps-n3
agents:
  - {start: [0.0, 0.0], step: [0.035294, 0.0]}
  - {start: [0.0, 1.0], step: [0.026504, -0.000661]}
  - {start: [0.0, 2.0], step: [0.017713, -0.001321]}
step: [0.035294, 0.0]   # default for agents without their own step (all have one here)
domains: 20
