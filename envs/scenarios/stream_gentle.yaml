name: stream_gentle
description: >
  A paper-like continual-learning stream beside the harsh `stream` world: the same floor
  (tiles, friction 1.1) the initial model is trained on, then three new surfaces whose
  friction stays in 0.45-0.8 (the paper's foams and artificial grass are all walkable
  without large slips) and whose textures are unlike the floor's tiles: grass-like (0.8),
  textured foam (stripes, 0.6) and foam (noise, 0.45), laid out along x and visited in
  that order, as in the paper's grass -> textured foam -> foam stream.
size: [32.0, 8.0]
default_surface: floor
surfaces:
  floor:         {friction: 1.1,  favorable: true, texture: {kind: tiles,   seed: 1}}
  grass:         {friction: 0.8,  favorable: true, texture: {kind: grass,   seed: 4}}
  textured_foam: {friction: 0.6,  favorable: true, texture: {kind: stripes, seed: 7}}
  foam:          {friction: 0.45, favorable: false, texture: {kind: noise,   seed: 8}}
patches:
  - {surface: grass,         rect: [8.0, 0.0, 16.0, 8.0]}
  - {surface: textured_foam, rect: [16.0, 0.0, 24.0, 8.0]}
  - {surface: foam,          rect: [24.0, 0.0, 32.0, 8.0]}
start: [2.0, 4.0, 0.0]
goal:  [30.0, 4.0, 0.0]
