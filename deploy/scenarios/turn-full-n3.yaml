# A chain of three turning in place about its centre (agent 2) by 0.2 rad: agent 2 trots on the spot,
# the end agents move 0.2 m on opposite arcs. Each agent walks the chord of its arc, which would
# shorten both bars by 1 − cos(0.1) ≈ 5 mm mid-way; steps are the displacements / (m_d − 3).
# The robots keep their heading (yaw 0): the team's layout turns, not the bodies.
name: turn-full-n3
description: Three agents 1 m apart turning 0.2 rad in place about the centre agent with two 0.5 kg bars, 20 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0], step: [0.0116864, 0.0011726]}
  - {start: [0.0, 1.0], step: [0.0, 0.0]}
  - {start: [0.0, 2.0], step: [-0.0116864, -0.0011726]}
step: [0.0, 0.0]
domains: 20
bars: {mass_kg: 0.5}
