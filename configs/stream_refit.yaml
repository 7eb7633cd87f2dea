# Table II with refit candidates (README "Refit candidates in the stream study"):
#   go2trav stream --scenario stream --seeds 42-46 --stream-orders 3 --config configs/stream_refit.yaml --out DIR
#
# continual.refit_every: every third update opportunity of CL-P and Replay is a candidate refitted
#   from new parameters (the initial fit's settings) on the initial floor fit split, the online
#   memory and the recent block, early-stopped on the floor model-selection split; the others are
#   the paper's <= 50-step candidates. Every candidate passes the same gate. The value is the
#   learning campaign's (configs/campaign_refit.yaml), fixed there before any refit result, as a
#   compute budget; it was not tuned on the stream.
# replay_initial: refits need the floor fit and model-selection splits, so the learners hold the
#   fit split as offline data, which the step candidates then replay beside the online memory
#   (the paper's study replays online contacts only).
# sensitivity_lrs: the lr sensitivity table belongs to the step candidates of the paper-protocol
#   study (`go2trav stream` without this file); with refits it would cost about an hour more.
replay_initial: true
continual:
  refit_every: 3
sensitivity_lrs: []
