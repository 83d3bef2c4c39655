name: sweep template
description: 0 ms, 40 % bernoulli
seed: 4
links:
- from: agent/*
  to: supervisor
  key: '**'
  loss:
    bernoulli: 0.4
- from: supervisor
  to: agent/*
  key: '**'
  loss:
    bernoulli: 0.4
- from: agent/*
  to: agent/*
  key: '**'
  loss:
    bernoulli: 0.4
