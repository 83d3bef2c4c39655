# SPDX-License-Identifier: Apache-2.0
# The sections of docs/RESULTS.md, in order: `coloco study report` regenerates that file from the output
# folders named here (format: docs/STUDIES.md). Paths are relative to `root` (the repository).
title: Results
root: ../..
notes: docs/results-notes
sections:
  - id: reduced
    title: Reduced order (Sec. 5, Fig. 5)
    command: coloco study reduced
    out: studies/reduced
    claim: >-
      The supervisory MPC on the interconnected LIP network brings every agent to its target; the
      individual MPC of Ref. [33] (each agent on its own LIP, ignoring the interaction forces) does not.
  - id: comms-reduced
    title: Communication effects (beyond the paper), reduced order
    command: coloco sweep deploy/studies/comms-reduced.yaml --jobs 2 --out studies/comms-reduced
    out: studies/comms-reduced
    claim: None (the paper assumes ideal communication); issue 5 asks where delay and loss break the scheme.
  - id: comms-distributed
    title: Communication effects on the distributed deployments (beyond the paper; issue 14), reduced order
    command: coloco sweep deploy/studies/comms-distributed.yaml --jobs 2 --out studies/comms-distributed
    out: studies/comms-distributed
    claim: >-
      None (the paper plans centrally). Issue 14 asks where the one-step-delay protocol and node-edge ADMM break
      under delay and loss on the agent-to-agent links, against the leader, which breaks at 50 ms.
  - id: distributed-full
    title: Distributed planning in full order (beyond the paper; issue 14)
    command: coloco sweep deploy/studies/distributed-full.yaml --jobs 2 --out studies/distributed-full
    out: studies/distributed-full
    claim: >-
      None (the paper plans centrally). Issue 14 asks that N = 2, 3, 4 straight walks and a triangle carrying a
      frame reach their targets with the one-step-delay protocol, each whole-body agent planning its own COPs.
  - id: full-n8
    title: Eight agents in a chain, full order (beyond the paper; issue 15)
    command: coloco sweep deploy/studies/full-n8.yaml --jobs 2 --out studies/full-n8
    out: studies/full-n8
    claim: >-
      None (the paper's largest team is N = 4). Issue 15 asks that a chain of eight 22-DOF agents walk 50 domains
      and arrive, with its cost per tick.
  - id: payload
    title: Unknown torso payload, full order (Sec. 6.1.1)
    command: coloco study deploy/studies/payload.yaml --jobs 2
    out: studies/payload
    claim: >-
      Over 50 domains, 2 / 3 / 4 agents carry unknown payloads of 20 / 34 / 48 kg on their torsos (57 /
      97 / 137 % of one 35 kg agent); without the supervisory MPC the agents cannot depart from their starts.
  - id: payload-one
    title: Unknown payload on one agent's torso, full order (beyond Sec. 6.1.1)
    command: coloco study deploy/studies/payload-one.yaml --jobs 2
    out: studies/payload-one
    claim: >-
      The paper does not say how the payloads sit on the torsos; here the whole mass is on agent 1, so the
      team is unequally loaded and the bar carries the difference.
  - id: bar
    title: Heavy bars between the end effectors, full order (Sec. 6.1.1)
    command: coloco study deploy/studies/bar.yaml --jobs 2
    out: studies/bar
    claim: >-
      Ignoring the arm's 0.5 kg payload limit, 2 / 3 / 4 agents carry 4.5 / 9 / 13.5 kg between their end
      effectors (4.5 kg per bar).
  - id: terrain
    title: Varying ground height profiles, full order (Sec. 6.1.2)
    command: coloco sweep deploy/studies/terrain.yaml --jobs 2 --out studies/terrain
    out: studies/terrain
    claim: N = 2 and 3 agents reach their targets on 100 unknown ground profiles with steps of ±1, ±2 cm (100 domains each).
  - id: comms-full
    title: Communication effects (beyond the paper), full order
    command: coloco sweep deploy/studies/comms-full.yaml --jobs 2 --out studies/comms-full
    out: studies/comms-full
    claim: None (the paper assumes ideal communication).
  - id: coupling-full
    title: Full order where the coupling matters (beyond the paper; issue 15)
    command: coloco sweep deploy/studies/coupling-full.yaml --jobs 1 --out studies/coupling-full
    out: studies/coupling-full
    claim: >-
      Without the supervisory MPC the agents cannot depart from their initial positions and fail on terrain;
      the paper's arms (RaiSim) couple the robots more strongly than the compliant arms here.
