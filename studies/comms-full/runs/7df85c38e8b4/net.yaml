name: sweep template
description: 0 ms
seed: 4
links:
- from: agent/*
  to: supervisor
  key: '**'
- from: supervisor
  to: agent/*
  key: '**'
- from: agent/*
  to: agent/*
  key: '**'
