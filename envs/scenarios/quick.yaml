name: quick
description: >
  A small world for tests and CI: a favourable floor and one slippery patch across the
  straight line from start to goal (6 m), with room to walk around it.
size: [8.0, 6.0]
default_surface: floor
surfaces:
  floor: {friction: 1.1, favorable: true,  texture: {kind: tiles, seed: 1}}
  ice:   {friction: 0.45, favorable: false, texture: {kind: noise, seed: 2}}
patches:
  - {surface: ice, rect: [3.0, 1.8, 5.0, 4.6]}
start: [1.0, 3.0, 0.0]
goal:  [7.0, 3.0, 0.0]
