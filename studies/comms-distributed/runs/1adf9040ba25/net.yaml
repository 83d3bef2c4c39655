name: sweep template
description: "100 ms \xB1 20 ms normal"
seed: 2
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 100.0
    jitter_ms: 20.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 100.0
    jitter_ms: 20.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 100.0
    jitter_ms: 20.0
    distribution: normal
