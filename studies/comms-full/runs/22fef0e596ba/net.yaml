name: sweep template
description: "20 ms \xB1 4 ms normal"
seed: 3
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 20.0
    jitter_ms: 4.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 20.0
    jitter_ms: 4.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 20.0
    jitter_ms: 4.0
    distribution: normal
