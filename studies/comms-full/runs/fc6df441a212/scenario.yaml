name: full-n2-payload20
description: Two agents with a 0.5 kg bar; agent 1 carries an unknown 20 kg box on
  its torso; 50 domains.
world: pybullet
agents:
- start:
  - 0.0
  - 0.0
  payload_kg: 20.0
- start:
  - 0.0
  - 1.0
step:
- 0.05
- 0.0
domains: 50
bars:
  mass_kg: 0.5
deployment: leader
comms:
  predict_stale: true
  predict_model: const_acc
seed: 3
