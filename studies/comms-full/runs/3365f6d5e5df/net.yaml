name: sweep template
description: 0 ms, 60 % bernoulli
seed: 4
links:
- from: agent/*
  to: supervisor
  key: '**'
  loss:
    bernoulli: 0.6
- from: supervisor
  to: agent/*
  key: '**'
  loss:
    bernoulli: 0.6
- from: agent/*
  to: agent/*
  key: '**'
  loss:
    bernoulli: 0.6
