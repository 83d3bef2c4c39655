# Reduced-order load case: N = 16 in a straight chain 1 m apart, neighbours in opposite trot phases
# (every bar is loaded at every step). The soak benchmark (benchmarks/bench_soak.py) runs it as 18
# processes; tests/test_soak.py runs a few of its domains.
name: chain-n16
agents:
  - {start: [0.0, 0.0], phase: 0}
  - {start: [0.0, 1.0], phase: 1}
  - {start: [0.0, 2.0], phase: 0}
  - {start: [0.0, 3.0], phase: 1}
  - {start: [0.0, 4.0], phase: 0}
  - {start: [0.0, 5.0], phase: 1}
  - {start: [0.0, 6.0], phase: 0}
  - {start: [0.0, 7.0], phase: 1}
  - {start: [0.0, 8.0], phase: 0}
  - {start: [0.0, 9.0], phase: 1}
  - {start: [0.0, 10.0], phase: 0}
  - {start: [0.0, 11.0], phase: 1}
  - {start: [0.0, 12.0], phase: 0}
  - {start: [0.0, 13.0], phase: 1}
  - {start: [0.0, 14.0], phase: 0}
  - {start: [0.0, 15.0], phase: 1}
step: [0.04, 0.0]
domains: 20
