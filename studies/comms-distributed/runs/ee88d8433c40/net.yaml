name: sweep template
description: "150 ms \xB1 30 ms normal"
seed: 0
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 150.0
    jitter_ms: 30.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 150.0
    jitter_ms: 30.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 150.0
    jitter_ms: 30.0
    distribution: normal
