name: quick
description: >
  A small world for tests and CI: a favourable floor and one slippery patch across the
  straight line from start to goal (6 m), with room to walk around it. The patch's
  friction is 0.3, not the paper's 0.45, for a larger contrast: the Go2's median planar
  slip at 0.5 m/s is 10.1 mm on 1.1, 14.2 mm on 0.45 (1.4x) and 16.8 mm on 0.3 (1.7x); the
  22 mm sphere foot's rolling (~1 cm per stance) keeps the ratio below 2x at every
  friction the trot survives (it falls at 0.2).
size: [8.0, 6.0]
default_surface: floor
surfaces:
  floor: {friction: 1.1, favorable: true,  texture: {kind: tiles, seed: 1}}
  ice:   {friction: 0.3, favorable: false, texture: {kind: noise, seed: 2}}
patches:
  - {surface: ice, rect: [3.0, 1.8, 5.0, 4.6]}
start: [1.0, 3.0, 0.0]
goal:  [7.0, 3.0, 0.0]
