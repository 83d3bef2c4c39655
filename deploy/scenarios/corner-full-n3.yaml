# Full-order counterpart of corner-n3: a chain of three carrying two 0.5 kg bars walks 0.315 m forward
# (+x), then from domain 11 on 0.28 m to the left (+y) without turning the bodies (yaw 0).
name: corner-full-n3
description: Three agents with two 0.5 kg bars walk 0.315 m forward, then turn 90° and walk 0.28 m left (20 domains).
world: pybullet
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
  - {start: [0.0, 2.0]}
step: [0.035, 0.0]
turns:
  - {domain: 11, step: [0.0, 0.035]}
domains: 20
bars: {mass_kg: 0.5}
