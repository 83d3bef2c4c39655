name: sweep template
description: "300 ms \xB1 60 ms normal"
seed: 4
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 300.0
    jitter_ms: 60.0
    distribution: normal
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 300.0
    jitter_ms: 60.0
    distribution: normal
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 300.0
    jitter_ms: 60.0
    distribution: normal
