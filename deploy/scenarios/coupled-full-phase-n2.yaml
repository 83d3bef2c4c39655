# Full-order counterpart of coupled-phase-n2: agent 2 trots on the other diagonal, so the two robots
# sway in opposite lateral directions and the bar carries the difference every step.
name: coupled-full-phase-n2
description: Two agents 1 m apart on opposite trot diagonals carrying a 0.5 kg bar, 0.05 m per step over 20 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0], phase: 0}
  - {start: [0.0, 1.0], phase: 1}
step: [0.05, 0.0]
domains: 20
bars: {mass_kg: 0.5}
