name: novel_sim
description: >
  Navigation where experience matters (issue 16): paper_sim's size, floor and 15 m goal, but
  two surfaces an offline model trained on paper_sim has never stepped on. `glaze_tiles`
  (friction 0.3) is unfavourable but looks benign: tiles like the floor, another seed and a
  slightly warmer tint. It spans the direct route (x 8-13, y 3.5-17). `frost` (friction 1.1)
  is favourable but looks like paper_sim's ice (noise texture, another seed); it fills the
  lower detour (y 0-3.5). The upper detour (y 17-20) is plain floor, so a bad-free detour
  exists either way. Measured median planar slip over the stance at 0.5 m/s (go2trav walk
  --scenario novel_sim --start X,Y,0 --cmd 0.5,0,0): floor 9.9 mm, glaze_tiles 20.1 mm (2.0x), frost 10.0 mm.
size: [30.0, 20.0]
default_surface: floor
surfaces:
  floor:       {friction: 1.1, static_friction: 1.2, favorable: true,  texture: {kind: tiles, seed: 1}}
  glaze_tiles: {friction: 0.3, static_friction: 0.35, favorable: false, texture: {kind: tiles, seed: 11, color: [204, 190, 170]}}
  frost:       {friction: 1.1, static_friction: 1.2, favorable: true,  texture: {kind: noise, seed: 12}}
patches:
  - {surface: glaze_tiles, rect: [8.0, 3.5, 13.0, 17.0]}
  - {surface: frost,       rect: [6.5, 0.0, 14.5, 3.5]}
start: [3.0, 10.0, 0.0]
goal:  [18.0, 10.0, 0.0]
