name: paper-n3
description: Three agents on a bent line trotting forward 0.03 m per step over 20
  domains.
agents:
- start:
  - 0.2
  - 1.0
- start:
  - 0.0
  - 0.0
- start:
  - -0.5
  - -1.0
step:
- 0.03
- 0.0
domains: 20
deployment: leader
comms:
  predict_stale: true
  plan_lead_ms: 240
seed: 2
