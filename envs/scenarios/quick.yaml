name: quick
description: >
  A small world for tests and CI: a favourable floor and one slippery patch across the
  straight line from start to goal (6 m), with room to walk around it. The patch's
  friction is 0.3, not the paper's 0.45: at 0.45 the Go2's median planar slip is only ~1.4x
  that on 1.1 (the sphere foot's rolling dominates), at 0.3 it is >= 2x on terrain meshes.
size: [8.0, 6.0]
default_surface: floor
surfaces:
  floor: {friction: 1.1, favorable: true,  texture: {kind: tiles, seed: 1}}
  ice:   {friction: 0.3, favorable: false, texture: {kind: noise, seed: 2}}
patches:
  - {surface: ice, rect: [3.0, 1.8, 5.0, 4.6]}
start: [1.0, 3.0, 0.0]
goal:  [7.0, 3.0, 0.0]
