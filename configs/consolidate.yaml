# Consolidating candidates (README "Consolidating candidates"): each CL-P / Replay candidate
# replays every online-memory row and every offline (fit-split) row beside its recent block,
# with the offline fit's batch size and weight decay (scripts.train's TrainConfig), so that its
# max_steps (50) steps pass about once over the data instead of ~60 times over 200 rows.
# The learning rate is still calibrated by the null-candidate rule (lr_calibration), now on
# this protocol. Use: go2trav campaign ... --config configs/consolidate.yaml
continual:
  replay_scope: consolidate
  batch_size: 256
  weight_decay: 0.01
