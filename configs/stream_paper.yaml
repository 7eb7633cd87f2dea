# Table II with the paper's protocol and no sensitivity table (README "Table II", "Paper protocol,
# full run"):
#   go2trav stream --scenario stream --seeds 42-46 --stream-orders 3 --config configs/stream_paper.yaml --out DIR
#
# Every candidate is the paper's <= 50-step candidate on the recent block and the online memory
# (StreamStudyConfig's defaults). sensitivity_lrs: the lr sensitivity table (4 lrs x 2 methods x
# every seed and order) would triple the run's time on the full recordings; the quick run
# (`go2trav stream --quick`, what `make demo` runs) keeps it.
sensitivity_lrs: []
