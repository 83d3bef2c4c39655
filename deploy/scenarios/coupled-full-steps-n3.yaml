# Full-order counterpart of coupled-steps-n3: the chain walks forward 0.6 m while turning by 0.15 rad
# about agent 1, every agent with its own step vector. The straight-line references between start and
# target would shorten the bars by ~3 mm mid-way, so the bars must bend the paths.
name: coupled-full-steps-n3
description: A turning chain of three agents (unequal steps) carrying two 0.5 kg bars over 20 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0], step: [0.035294, 0.0]}
  - {start: [0.0, 1.0], step: [0.026504, -0.000661]}
  - {start: [0.0, 2.0], step: [0.017713, -0.001321]}
step: [0.035294, 0.0]
domains: 20
bars: {mass_kg: 0.5}
