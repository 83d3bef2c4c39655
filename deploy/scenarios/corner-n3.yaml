# A team that changes direction mid-walk (issue 15): the chain of three (1 m apart along y) trots
# 0.315 m forward (+x, 9 steps of 0.035 m), then from domain 11 on walks 0.28 m to the left (+y,
# 8 steps), keeping its heading and its formation. The bars keep their lengths along the reference
# polyline; the corner (a 90° turn of the velocity within a domain) is what they have to carry.
name: corner-n3
description: Three agents in a chain walk 0.315 m forward, then turn 90° and walk 0.28 m to the left (20 domains).
agents:
  - {start: [0.0, 0.0]}
  - {start: [0.0, 1.0]}
  - {start: [0.0, 2.0]}
step: [0.035, 0.0]
turns:
  - {domain: 11, step: [0.0, 0.035]}
domains: 20
