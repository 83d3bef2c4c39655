name: sweep template
description: "200 ms \xB1 40 ms normal"
seed: 0
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 200.0
    jitter_ms: 40.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 200.0
    jitter_ms: 40.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 200.0
    jitter_ms: 40.0
    distribution: normal
