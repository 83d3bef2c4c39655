# Loads the coupling: agent 2 trots on the other diagonal (out of phase), so the two agents'
# COMs sway in opposite lateral directions and the bar must carry the difference.
name: coupled-phase-n2
agents:
  - {start: [0.0, 0.0], phase: 0}
  - {start: [0.0, 1.0], phase: 1}
step: [0.05, 0.0]
domains: 20
