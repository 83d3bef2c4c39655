# Full-order team that changes direction mid-walk (issue 15): a chain of three (1 m apart along y) with
# two 0.5 kg bars trots 0.2 m forward (+x, 5 steps of 0.04 m), then from domain 7 on 0.16 m to the left
# (+y, 4 steps) without turning the bodies (yaw 0) and keeping its formation: along the reference
# polyline the bars keep their lengths; the corner is what they carry. 12 domains (the coupling-full
# study's length); straight-full-n3.yaml is the same team walking straight.
name: corner-full-n3
description: Three agents with two 0.5 kg bars walk 0.2 m forward, then turn 90° and walk 0.16 m left (12 domains).
world: pybullet
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
  - {start: [0.0, 2.0]}
step: [0.04, 0.0]
turns:
  - {domain: 7, step: [0.0, 0.04]}
domains: 12
bars: {mass_kg: 0.5}
