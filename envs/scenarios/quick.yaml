name: quick
description: >
  A small world for tests and CI: a favourable floor and one slippery patch across the
  straight line from start to goal (6 m), with room to walk around it. The patch's
  friction is 0.3, not the paper's 0.45, so that slip doubles: the Go2's median planar
  slip over the stance at 0.5 m/s (go2trav walk) is 11.8 mm on flat 1.1, 22.5 mm on 0.45
  (1.9x) and 25.9 mm on 0.3 (2.2x); on this world's meshes, floor 12.3 mm and ice 25-26 mm.
size: [8.0, 6.0]
default_surface: floor
surfaces:
  floor: {friction: 1.1, favorable: true,  texture: {kind: tiles, seed: 1}}
  ice:   {friction: 0.3, favorable: false, texture: {kind: noise, seed: 2}}
patches:
  - {surface: ice, rect: [3.0, 1.8, 5.0, 4.6]}
start: [1.0, 3.0, 0.0]
goal:  [7.0, 3.0, 0.0]
