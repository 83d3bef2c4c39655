# SPDX-License-Identifier: Apache-2.0
# Full order where the coupling matters (issue 15), sized to one core of this shared 2-core machine
# (90 min of worker time at nice 19). Every run walks 12 domains (3.84 s simulated; the scenario files have 20,
# corner-full-n3 has 12; the steps of turn-full-n3 were derived for 20, so over 12 its end links would
# shorten by ≈ 5 mm mid-way: far inside the 5 cm tolerance).
#
# Planners: the paper's network MPC (controller: supervisory, link hold 0), the network MPC with link hold
# 5 rad/s (mpc: link-hold), the individual baseline (controller: individual), the distributed deployment
# (blocks 10-13). Arms: wbc.arm compliant
# (the shipped gains), stiff (STIFF_ARM_GAIN on end effector and wrist), locked (the end effector welded
# to the torso); the same gains for every planner of a point.
#
# Blocks 0, 1 (unknown ±1 cm steps on 0.05 m cells from x = 0.35 m, so the front feet meet them from the
# first steps and each step of 0.05 m lands on a cell of its own): the ground profile is what a seed
# changes, terrain.seed 0 … 9, so each point is a rate over 10 profiles: out of phase N = 2 × network MPC /
# baseline × locked arms = 20 runs (with compliant arms the flat runs and the terrain study already show
# both walking; link hold left out for the budget). The first version used 0.25 m cells: in 12 domains the
# pair crossed only two of them, and the 10 seeds gave three distinct outcomes.
# Blocks 2 … 9 (flat ground, ideal links): a run is deterministic, so one run per point (seeds [0]; rerunning
# a flat point gives the same figures): 6 scenarios — the straight walk as the control, out of phase
# (N = 2), the turn in place (N = 3), the direction change (N = 3), the zig-zag with alternating phases
# (N = 4), the heavy bars (4.5 kg each, N = 3) — × 3 planners × 3 arms = 54 runs.
# 74 runs: the first version took 4043 s of worker time (one worker at nice 19, load 3-18; 17-107 s per run);
# it was rerun from scratch after the supervisor-footholds fix (docs/COSIM.md), terrain first. Left out for
# the budget: the turning chain coupled-full-steps-n3 (like the turn in place, milder), heavy-full-n2
# (symmetric: both planners identical) and heavy-full-n4 (all three run in session 13: blocks 14, 15).
# Blocks 10, 11 (appended in session 12, so blocks 0 … 9 keep their indices and their runs their keys;
# tests/test_sweep.py guards both): the distributed deployment (one-step-delay local QPs over the agent <-> agent
# links, docs/SUPERVISOR.md "Full order"; it needs controller supervisory and link hold 0) on the same six flat
# manoeuvres × 3 arms = 18 runs (all six accept it), and out of phase on the 10 step profiles with locked arms =
# 10 runs. Rows without a deployment label (blocks 0 … 9) are the scenarios' default, the leader.
# Blocks 12, 13 (appended in session 12): blocks 10, 11 again with the agreement weight rho = 1000 /m^2 (a
# sensitivity picked on one diagnostic point, out of phase with locked arms; the notes say so) = 28 runs.
# Blocks 14, 15 (session 13): the three manoeuvres left out before (the turning chain, heavy-full-n2,
# heavy-full-n4) x network / link hold / baseline x 3 arms = 27 runs.
# 157 runs: the 28 distributed ones of blocks 10, 11 took 1081 s of worker time (one worker at nice 19, load
# 10-42; 21-59 s per run), those of blocks 12, 13 1377 s (16-90 s per run), blocks 14, 15 365 s (--jobs 2, load
# 2-4), the 74 others 4325 s.
# The pooled tables give the success rates with Wilson intervals over scenarios and profiles.
# Run:  nice -n 19 coloco sweep deploy/studies/coupling-full.yaml --jobs 1 --out studies/coupling-full
#       (resumable: the same command skips the finished runs; docs/SWEEPS.md)

name: coupling-full
description: >-
  Full-order coupled manoeuvres (straight control, out of phase, turn in place, direction change, zig-zag,
  heavy bars; 12 domains) on flat ground, and out of phase on 10 unknown ±1 cm step profiles: network MPC vs
  link hold vs the individual baseline vs the distributed deployment × compliant / stiff / locked arms; success
  (Wilson 95 %), final error, peak / RMS bar force, link drift, peak leg torque.
scenario: ../scenarios/coupled-full-phase-n2.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
overrides:
  domains: 12
  terrain: {heights_cm: [-1.0, 1.0], cell_m: 0.05, start_x: 0.35}
grid:
  # 0, 1: out of phase on 10 unknown step profiles of 0.05 m cells, locked arms (first: the rates need them)
  - scenario: &phase {phase-n2: ../scenarios/coupled-full-phase-n2.yaml}
    terrain.kind: [steps]
    terrain.seed: &profiles [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    controller: [supervisory]
    mpc: {network: {link_hold: 0.0}}
    wbc.arm: [locked]
  - scenario: *phase
    terrain.kind: [steps]
    terrain.seed: *profiles
    controller: [individual]
    mpc: &none {none: {link_hold: 0.0}}
    wbc.arm: [locked]
  # 2, 3: flat ground, one run per point (the first half; a cut-off sweep holds whole comparisons)
  - scenario: &first
      straight-n3: ../scenarios/straight-full-n3.yaml
      phase-n2: ../scenarios/coupled-full-phase-n2.yaml
      corner-n3: ../scenarios/corner-full-n3.yaml
    terrain.kind: [flat]
    controller: [supervisory]
    mpc: &network {network: {link_hold: 0.0}, link-hold: {link_hold: 5.0}}
    wbc.arm: &arms [compliant, stiff, locked]
  - scenario: *first
    terrain.kind: [flat]
    controller: [individual]
    mpc: *none
    wbc.arm: *arms
  # 4 … 9: the second half of the flat manoeuvres, one scenario at a time
  - scenario: {turn-n3: ../scenarios/turn-full-n3.yaml}
    terrain.kind: [flat]
    controller: [supervisory]
    mpc: *network
    wbc.arm: *arms
  - scenario: {turn-n3: ../scenarios/turn-full-n3.yaml}
    terrain.kind: [flat]
    controller: [individual]
    mpc: *none
    wbc.arm: *arms
  - scenario: {zigzag-n4: ../scenarios/coupled-full-n4.yaml}
    terrain.kind: [flat]
    controller: [supervisory]
    mpc: *network
    wbc.arm: *arms
  - scenario: {zigzag-n4: ../scenarios/coupled-full-n4.yaml}
    terrain.kind: [flat]
    controller: [individual]
    mpc: *none
    wbc.arm: *arms
  - scenario: {heavy-n3: ../scenarios/heavy-full-n3.yaml}
    terrain.kind: [flat]
    controller: [supervisory]
    mpc: *network
    wbc.arm: *arms
  - scenario: {heavy-n3: ../scenarios/heavy-full-n3.yaml}
    terrain.kind: [flat]
    controller: [individual]
    mpc: *none
    wbc.arm: *arms
  # 10: the distributed deployment (one-step-delay local QPs, docs/SUPERVISOR.md "Full order"; controller
  # supervisory, link hold 0) on the six flat manoeuvres × the three arms (appended: blocks 0 … 9 keep their
  # indices and their runs their keys; tests/test_sweep.py)
  - scenario: &flat
      straight-n3: ../scenarios/straight-full-n3.yaml
      phase-n2: ../scenarios/coupled-full-phase-n2.yaml
      corner-n3: ../scenarios/corner-full-n3.yaml
      turn-n3: ../scenarios/turn-full-n3.yaml
      zigzag-n4: ../scenarios/coupled-full-n4.yaml
      heavy-n3: ../scenarios/heavy-full-n3.yaml
    terrain.kind: [flat]
    deployment: &distributed [distributed]
    controller: [supervisory]
    mpc: {network: {link_hold: 0.0}}
    wbc.arm: *arms
  # 11: the distributed deployment out of phase on the 10 step profiles, locked arms (as blocks 0, 1)
  - scenario: *phase
    terrain.kind: [steps]
    terrain.seed: *profiles
    deployment: *distributed
    controller: [supervisory]
    mpc: {network: {link_hold: 0.0}}
    wbc.arm: [locked]
  # 12, 13: blocks 10, 11 with the agreement weight ρ = 1000 /m² instead of the full-order default 100 (a
  # sensitivity: chosen on one diagnostic point, out of phase with locked arms, where 1000 arrived and 100, 10000
  # did not; the zig-zag missed at all three)
  - scenario: *flat
    terrain.kind: [flat]
    deployment: *distributed
    controller: [supervisory]
    mpc: &rho {rho1000: {link_hold: 0.0, agreement_weight: 1000.0}}
    wbc.arm: *arms
  - scenario: *phase
    terrain.kind: [steps]
    terrain.seed: *profiles
    deployment: *distributed
    controller: [supervisory]
    mpc: *rho
    wbc.arm: [locked]
  # 14, 15 (session 13): the manoeuvres first left out for the budget — the turning chain with unequal steps
  # (coupled-full-steps-n3) and the heavy bars (4.5 kg each) for N = 2 and N = 4 — flat, network MPC / link hold /
  # baseline × 3 arms, appended as 10 … 13 were
  - scenario: &more
      chain-turn-n3: ../scenarios/coupled-full-steps-n3.yaml
      heavy-n2: ../scenarios/heavy-full-n2.yaml
      heavy-n4: ../scenarios/heavy-full-n4.yaml
    terrain.kind: [flat]
    controller: [supervisory]
    mpc: *network
    wbc.arm: *arms
  - scenario: *more
    terrain.kind: [flat]
    controller: [individual]
    mpc: *none
    wbc.arm: *arms
pools:
  - [terrain.kind, deployment, controller, mpc, wbc.arm]
  - [scenario, terrain.kind, deployment, controller, mpc]
figures:
  - {kind: outcomes, blocks: [2, 3, 4, 5, 6, 7, 8, 9], name: fig-outcomes-flat}
  - {kind: outcomes, blocks: [0, 1], name: fig-outcomes-steps}
  - {kind: outcomes, blocks: [10, 11], name: fig-outcomes-distributed}
  - {kind: outcomes, blocks: [12, 13], name: fig-outcomes-distributed-rho1000}
  - {kind: outcomes, blocks: [14, 15], name: fig-outcomes-more}
