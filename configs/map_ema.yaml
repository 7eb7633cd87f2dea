# The paper's temporal fusion (Sec. III-E): each cell's tau is an exponential moving average over
# frames, the same as `go2trav map --paper`. The default, `variance`, weights each frame by its
# predicted variance (README "Fusion: why `variance` is the default").
# Use: go2trav benchmark|map|trials|campaign ... --config configs/map_ema.yaml
map:
  temporal: ema
