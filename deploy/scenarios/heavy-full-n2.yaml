# Heavy bars: the paper's bar masses, 4.5 kg per bar (4.5 kg in all for N = 2), unknown to the controllers;
# a straight walk side by side 1 m apart, 0.04 m per step.
name: heavy-full-n2
description: 2 agents in a row carrying 1 bars of 4.5 kg, 0.04 m per step over 20 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
step: [0.04, 0.0]
domains: 20
bars: {mass_kg: 4.5}
