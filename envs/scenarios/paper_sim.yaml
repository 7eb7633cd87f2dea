name: paper_sim
description: >
  The paper's simulated navigation scenario (Sec. IV-A): one favourable surface with high
  friction (mu_d 1.1, mu_s 1.2) and two visually distinct unfavourable surfaces with low
  friction (mu_d 0.45, mu_s 0.5), with a ramp and a bump. The straight line from start to
  goal (15 m) crosses the ice patch; detours exist above and below it (the lower one
  squeezes between ice and sand). Frictions are kept at the paper's values, although at
  0.45 the Go2's median planar slip at 0.5 m/s is only 1.9x that on 1.1 (22.7 against
  11.8 mm here); quick and stream use 0.3, where it is 2.2x.
size: [30.0, 20.0]
default_surface: floor
surfaces:
  floor: {friction: 1.1, static_friction: 1.2, favorable: true,  texture: {kind: tiles,   seed: 1}}
  ice:   {friction: 0.45, static_friction: 0.5, favorable: false, texture: {kind: noise,   seed: 2}}
  sand:  {friction: 0.45, static_friction: 0.5, favorable: false, texture: {kind: stripes, seed: 3}}
patches:
  - {surface: ice,  rect: [6.5, 5.5, 14.5, 14.5]}
  - {surface: sand, polygon: [[8.0, 0.0], [15.0, 0.0], [15.0, 3.5], [8.0, 2.5]]}
  - {surface: sand, rect: [20.0, 13.0, 25.0, 18.0]}
elevation:
  - {kind: ramp, rect: [15.5, 0.0, 17.5, 20.0], rise: 0.12, axis: x}
  - {kind: bump, center: [10.5, 16.8], radius: 1.5, height: 0.10}
start: [3.0, 10.0, 0.0]
goal:  [18.0, 10.0, 0.0]
