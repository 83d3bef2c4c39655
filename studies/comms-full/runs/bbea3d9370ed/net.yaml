name: sweep template
description: 0 ms, 20 % gilbert_elliott (bursts of 4)
seed: 2
links:
- from: agent/*
  to: supervisor
  key: '**'
  loss:
    gilbert_elliott:
      p: 0.0625
      r: 0.25
      loss_bad: 1.0
      loss_good: 0.0
- from: supervisor
  to: agent/*
  key: '**'
  loss:
    gilbert_elliott:
      p: 0.0625
      r: 0.25
      loss_bad: 1.0
      loss_good: 0.0
- from: agent/*
  to: agent/*
  key: '**'
  loss:
    gilbert_elliott:
      p: 0.0625
      r: 0.25
      loss_bad: 1.0
      loss_good: 0.0
