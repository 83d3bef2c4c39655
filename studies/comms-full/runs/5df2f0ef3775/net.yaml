name: sweep template
description: "100 ms \xB1 20 ms normal, 20 % bernoulli"
seed: 2
links:
- from: agent/*
  to: supervisor
  key: '**'
  delay:
    base_ms: 100.0
    jitter_ms: 20.0
    distribution: normal
  loss:
    bernoulli: 0.2
- from: supervisor
  to: agent/*
  key: '**'
  delay:
    base_ms: 100.0
    jitter_ms: 20.0
    distribution: normal
  loss:
    bernoulli: 0.2
- from: agent/*
  to: agent/*
  key: '**'
  delay:
    base_ms: 100.0
    jitter_ms: 20.0
    distribution: normal
  loss:
    bernoulli: 0.2
