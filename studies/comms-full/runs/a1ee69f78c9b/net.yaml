name: sweep template
description: "50 ms \xB1 10 ms normal"
seed: 0
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 50.0
    jitter_ms: 10.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 50.0
    jitter_ms: 10.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 50.0
    jitter_ms: 10.0
    distribution: normal
