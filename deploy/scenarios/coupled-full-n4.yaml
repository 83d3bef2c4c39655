# Full-order counterpart of coupled-n4: N = 4 in a zig-zag chain with alternating phases; every bar
# is loaded (the chain is not straight, and neighbours sway in opposite directions).
name: coupled-full-n4
description: Four agents in a zig-zag with alternating trot phases carrying three 0.5 kg bars, 0.04 m per step over 20 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0], phase: 0}
  - {start: [0.3, 1.0], phase: 1}
  - {start: [0.0, 2.0], phase: 0}
  - {start: [0.3, 3.0], phase: 1}
step: [0.04, 0.0]
domains: 20
bars: {mass_kg: 0.5}
