name: sweep template
description: 0 ms, 20 % bernoulli
seed: 2
links:
- from: agent/*
  to: supervisor
  key: '**'
  loss:
    bernoulli: 0.2
- from: supervisor
  to: agent/*
  key: '**'
  loss:
    bernoulli: 0.2
- from: agent/*
  to: agent/*
  key: '**'
  loss:
    bernoulli: 0.2
