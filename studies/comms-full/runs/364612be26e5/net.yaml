name: sweep template
description: "1000 ms \xB1 200 ms normal"
seed: 1
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 1000.0
    jitter_ms: 200.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 1000.0
    jitter_ms: 200.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 1000.0
    jitter_ms: 200.0
    distribution: normal
