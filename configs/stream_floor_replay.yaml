# The ablation's middle row (README "Table II", "What each half does"): the paper's step candidates
# with the initial floor fit split replayed beside the online memory, and no refits:
#   go2trav stream --scenario stream --seeds 42-46 --stream-orders 3 --config configs/stream_floor_replay.yaml --out DIR
#
# It is configs/stream_refit.yaml without `continual.refit_every`, so that the two rows differ in
# the refits alone; configs/stream_paper.yaml differs from it in `replay_initial` alone.
replay_initial: true
sensitivity_lrs: []
