name: sweep template
description: "10 ms \xB1 2 ms normal"
seed: 4
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 10.0
    jitter_ms: 2.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 10.0
    jitter_ms: 2.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 10.0
    jitter_ms: 2.0
    distribution: normal
