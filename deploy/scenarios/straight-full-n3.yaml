# The control of the coupling-full study: the team of corner-full-n3 / heavy-full-n3 (a chain of three
# 1 m apart along y, two 0.5 kg bars, same trot phase) walking straight ahead 0.04 m per step, so that
# what the manoeuvres add to the bar loads (and what the arm stiffness alone does) can be told apart.
name: straight-full-n3
description: Three agents in a row with two 0.5 kg bars walking straight, 0.04 m per step over 20 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
  - {start: [0.0, 2.0]}
step: [0.04, 0.0]
domains: 20
bars: {mass_kg: 0.5}
