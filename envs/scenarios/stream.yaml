name: stream
description: >
  The continual-learning stream world: the "floor" area the initial model is trained on,
  then three new surfaces that differ in look and friction from the floor, laid out as
  separate areas along x and visited in order (grass-like, gravel-like, planks-like).
  Gravel and planks share friction 0.3, below the paper's 0.45, so that slip doubles
  (median planar slip at 0.5 m/s along x: floor 11.8 mm, grass 15.4, gravel 25.6 (2.2x);
  at 0.45 it would be 1.9x, see quick). At 0.25 the trot fell while curving at 0.5 m/s.
size: [32.0, 8.0]
default_surface: floor
surfaces:
  floor:  {friction: 1.1, favorable: true,  texture: {kind: tiles,  seed: 1}}
  grass:  {friction: 0.8, favorable: true,  texture: {kind: grass,  seed: 4}}
  gravel: {friction: 0.3, favorable: false, texture: {kind: gravel, seed: 5}}
  planks: {friction: 0.3,  favorable: false, texture: {kind: planks, seed: 6}}
patches:
  - {surface: grass,  rect: [8.0, 0.0, 16.0, 8.0]}
  - {surface: gravel, rect: [16.0, 0.0, 24.0, 8.0]}
  - {surface: planks, rect: [24.0, 0.0, 32.0, 8.0]}
start: [2.0, 4.0, 0.0]
goal:  [30.0, 4.0, 0.0]
