name: sweep template
description: "400 ms \xB1 80 ms normal"
seed: 0
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 400.0
    jitter_ms: 80.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 400.0
    jitter_ms: 80.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 400.0
    jitter_ms: 80.0
    distribution: normal
