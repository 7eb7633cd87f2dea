# The README's learning campaign (README "Refit candidates"): go2trav campaign ... --config configs/campaign_refit.yaml
#
# continual.refit_every: every third update opportunity of CL-P and Replay is a candidate refitted
#   from new parameters on the offline fit split, the online memory and the recent block (the
#   offline fit's settings, early stopping on the offline model-selection split); the others are
#   the paper's <= 50-step candidates. Every candidate passes the same gate. Fixed before any
#   refit result was seen, as a compute budget: a refit costs about 6 s of one core against
#   well under 1 s for a step candidate.
# trials.association_views: the continual learner's samples are built like the offline model's
#   training data, which reproduce's recipe collects with `collect --views 8` (each contact paired
#   with up to 8 pre-touchdown views of its cell); the paper's rule, and the default, is 1.
continual:
  refit_every: 3
trials:
  association_views: 8
