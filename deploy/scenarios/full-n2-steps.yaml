# Full-order N = 2 on unknown terrain (paper Sec. 6.1.2): random ±1 cm steps along x, 0.25 m cells.
name: full-n2-steps
description: Two agents with a 0.5 kg bar on unknown ±1 cm steps (seed 1), 0.05 m per step over 50 domains.
world: pybullet
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
step: [0.05, 0.0]
domains: 50
bars: {mass_kg: 0.5}
terrain: {kind: steps, heights_cm: [-1.0, 1.0], seed: 1, cell_m: 0.25}   # unknown to the controllers
