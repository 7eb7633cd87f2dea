"""Each command's own bad flags for the table of :mod:`tests.scripts.bad_input_cases`, grouped by
command: (id, argv, text the single stderr line must contain)."""

OUT = "{out}"  # the test's --out
SC = ["--scenario", "quick"]

COMMAND_CASES = [
    # collect
    ("collect-minutes-nan", ["collect", *SC, "--minutes", "nan", "--out", OUT], "--minutes"),
    ("collect-minutes-inf", ["collect", *SC, "--minutes", "inf", "--out", OUT], "--minutes"),
    ("collect-minutes-neg", ["collect", *SC, "--minutes", "-1", "--out", OUT], "--minutes"),
    ("collect-minutes-0", ["collect", *SC, "--minutes", "0", "--out", OUT], "--minutes"),
    ("collect-speed-neg", ["collect", *SC, "--minutes", "1", "--speed", "-1", "--out", OUT], "--speed"),
    ("collect-speed-0", ["collect", *SC, "--minutes", "1", "--speed", "0", "--out", OUT], "--speed"),
    ("collect-speed-9", ["collect", *SC, "--minutes", "1", "--speed", "9", "--out", OUT], "--speed"),
    ("collect-views-0", ["collect", *SC, "--minutes", "1", "--views", "0", "--out", OUT], "--views"),
    ("collect-views-1000", ["collect", *SC, "--minutes", "1", "--views", "1000", "--out", OUT], "--views"),
    ("collect-seed-neg", ["collect", *SC, "--minutes", "1", "--seed", "-1", "--out", OUT], "--seed"),
    ("collect-session-empty", ["collect", *SC, "--minutes", "1", "--session-id", " ", "--out", OUT], "--session-id"),
    (
        "collect-append-unreadable",
        ["collect", *SC, "--minutes", "0.1", "--append", "--out", "{d}/append_bad"],
        "shard_000000.npz",
    ),
    (
        "collect-append-taken-id",
        ["collect", *SC, "--minutes", "0.1", "--append", "--session-id", "s", "--out", "{d}/append_taken"],
        "--session-id",
    ),
    # map
    ("map-no-model", ["map", *SC, "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-missing", ["map", *SC, "--model", "{d}/none.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-truncated", ["map", *SC, "--model", "{d}/truncated.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-text", ["map", *SC, "--model", "{d}/text.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-model-folder", ["map", *SC, "--model", "{d}/folder.pt", "--minutes", "1", "--out", OUT], "--model"),
    ("map-minutes-nan", ["map", *SC, "--model", "{model}", "--minutes", "nan", "--out", OUT], "--minutes"),
    ("map-speed-inf", ["map", *SC, "--model", "{model}", "--minutes", "1", "--speed", "inf", "--out", OUT], "--speed"),
    (
        "map-lambda-neg",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--fusion-lambda", "-1", "--out", OUT],
        "--fusion-lambda",
    ),
    (
        "map-lambda-nan",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--fusion-lambda", "nan", "--out", OUT],
        "--fusion-lambda",
    ),
    (
        "map-range-0",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--max-range", "0", "--out", OUT],
        "--max-range",
    ),
    (
        "map-weights",
        ["map", *SC, "--model", "{model}", "--minutes", "1", "--weights", "heavy", "--out", OUT],
        "--weights",
    ),
    # trials
    ("trials-methods", ["trials", *SC, "--methods", "teleport", "--out", OUT], "--methods"),
    ("trials-no-model", ["trials", *SC, "--methods", "offline", "--out", OUT], "--model"),
    ("trials-model-truncated", ["trials", *SC, "--model", "{d}/truncated.pt", "--out", OUT], "--model"),
    ("trials-model-text", ["trials", *SC, "--model", "{d}/text.pt", "--methods", "clp", "--out", OUT], "--model"),
    ("trials-trials-0", ["trials", *SC, "--methods", "oracle", "--trials", "0", "--out", OUT], "--trials"),
    ("trials-trials-neg", ["trials", *SC, "--methods", "oracle", "--trials", "-3", "--out", OUT], "--trials"),
    ("trials-workers-0", ["trials", *SC, "--methods", "oracle", "--workers", "0", "--out", OUT], "--workers"),
    ("trials-max-time-neg", ["trials", *SC, "--methods", "oracle", "--max-time", "-1", "--out", OUT], "--max-time"),
    ("trials-max-time-nan", ["trials", *SC, "--methods", "oracle", "--max-time", "nan", "--out", OUT], "--max-time"),
    (
        "trials-jitter-neg",
        ["trials", *SC, "--methods", "oracle", "--start-jitter", "-1", "0", "--out", OUT],
        "--start-jitter",
    ),
    (
        "trials-jitter-nan",
        ["trials", *SC, "--methods", "oracle", "--start-jitter", "nan", "0", "--out", OUT],
        "--start-jitter",
    ),
    ("trials-lethal-big", ["trials", *SC, "--methods", "oracle", "--lethal-tau", "1.5", "--out", OUT], "--lethal-tau"),
    ("trials-lethal-neg", ["trials", *SC, "--methods", "oracle", "--lethal-tau", "-0.1", "--out", OUT], "--lethal-tau"),
    ("trials-weights", ["trials", *SC, "--methods", "oracle", "--weights", "1,2", "--out", OUT], "--weights"),
    ("trials-backend", ["trials", *SC, "--backend", "mpi", "--out", OUT], "--backend"),
    ("trials-seed-neg", ["trials", *SC, "--methods", "oracle", "--seed", "-5", "--out", OUT], "--seed"),
    # train
    ("train-data-missing", ["train", "--data", "{d}/none", "--out", OUT], "--data"),
    ("train-data-file", ["train", "--data", "{d}/a_file", "--out", OUT], "--data"),
    ("train-data-empty", ["train", "--data", "{d}/empty", "--out", OUT], "--data"),
    ("train-inf-row", ["train", "--data", "{d}/inf", "--out", OUT], "row 3"),
    ("train-nan-row", ["train", "--data", "{d}/nan", "--out", OUT], "row 3"),
    ("train-truncated-shard", ["train", "--data", "{d}/trunc", "--out", OUT], "shard_000000.npz"),
    ("train-epochs-0", ["train", "--data", "{d}/good", "--max-epochs", "0", "--out", OUT], "--max-epochs"),
    ("train-epochs-neg", ["train", "--data", "{d}/good", "--max-epochs", "-5", "--out", OUT], "--max-epochs"),
    ("train-threads-neg", ["train", "--data", "{d}/good", "--threads", "-2", "--out", OUT], "--threads"),
    ("train-threads-0", ["train", "--data", "{d}/good", "--threads", "0", "--out", OUT], "--threads"),
    ("train-config-missing", ["train", "--data", "{d}/good", "--config", "{d}/none.yaml", "--out", OUT], "--config"),
    (
        "train-config-malformed",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_malformed.yaml", "--out", OUT],
        "--config",
    ),
    ("train-config-list", ["train", "--data", "{d}/good", "--config", "{d}/cfg_list.yaml", "--out", OUT], "--config"),
    (
        "train-config-not-utf8",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_notutf8.yaml", "--out", OUT],
        "--config",
    ),
    (
        "train-config-unknown",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_unknown.yaml", "--out", OUT],
        "--config",
    ),
    (
        "train-config-bad-value",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_epochs.yaml", "--out", OUT],
        "--config",
    ),
    # a command's own sections: NaN passed its dataclass's `< 0` checks, and fit() then ran every
    # epoch for a model it could not validate
    (
        "train-config-nan",
        ["train", "--data", "{d}/good", "--config", "{d}/cfg_train_nan.yaml", "--out", OUT],
        "'train.min_delta': must be a finite number",
    ),
    # walk
    (
        "walk-duration-nan",
        ["walk", "--friction", "1", "--duration", "nan", "--cmd", "0,0,0", "--out", OUT],
        "--duration",
    ),
    (
        "walk-duration-inf",
        ["walk", "--friction", "1", "--duration", "inf", "--cmd", "0,0,0", "--out", OUT],
        "--duration",
    ),
    (
        "walk-duration-neg",
        ["walk", "--friction", "1", "--duration", "-1", "--cmd", "0,0,0", "--out", OUT],
        "--duration",
    ),
    (
        "walk-settle-neg",
        ["walk", "--friction", "1", "--duration", "1", "--settle", "-1", "--cmd", "0,0,0", "--out", OUT],
        "--settle",
    ),
    ("walk-friction-0", ["walk", "--friction", "0", "--duration", "1", "--cmd", "0,0,0", "--out", OUT], "--friction"),
    (
        "walk-friction-1e9",
        ["walk", "--friction", "1e9", "--duration", "1", "--cmd", "0,0,0", "--out", OUT],
        "--friction",
    ),
    (
        "walk-friction-nan",
        ["walk", "--friction", "nan", "--duration", "1", "--cmd", "0,0,0", "--out", OUT],
        "--friction",
    ),
    ("walk-cmd-two", ["walk", "--friction", "1", "--duration", "1", "--cmd", "0.4,0", "--out", OUT], "--cmd"),
    ("walk-cmd-nan", ["walk", "--friction", "1", "--duration", "1", "--cmd", "nan,0,0", "--out", OUT], "--cmd"),
    (
        "walk-start-off-world",
        ["walk", *SC, "--duration", "1", "--cmd", "0,0,0", "--start", "99,99,0", "--out", OUT],
        "--start",
    ),
    (
        "walk-start-footprint",
        ["walk", *SC, "--duration", "1", "--cmd", "0,0,0", "--start", "0.2,3,0", "--out", OUT],
        "--start",
    ),
    ("walk-start-two", ["walk", *SC, "--duration", "1", "--cmd", "0,0,0", "--start", "1,2", "--out", OUT], "--start"),
    (
        "walk-start-off-plane",
        ["walk", "--friction", "1", "--duration", "1", "--cmd", "0,0,0", "--start", "99,0,0", "--out", OUT],
        "--start",
    ),
    (
        "walk-dt-neg",
        ["walk", "--friction", "1", "--duration", "1", "--cmd", "0,0,0", "--dt", "-1", "--out", OUT],
        "--dt",
    ),
    (
        "walk-seed-neg",
        ["walk", "--friction", "1", "--duration", "1", "--random-commands", "--seed", "-1", "--out", OUT],
        "--seed",
    ),
    # plan
    ("plan-both-sources", ["plan", *SC, "--oracle", "--costmap", "{d}/nokeys.npz", "--out", OUT], "--costmap"),
    ("plan-no-source", ["plan", *SC, "--out", OUT], "--oracle"),
    # the generator's window grows with the radius squared: 1e10 m ran out of memory
    (
        "plan-turning-radius-huge",
        ["plan", *SC, "--oracle", "--turning-radius", "1e10", "--out", OUT],
        "--turning-radius",
    ),
    (
        "trials-config-turning-radius-huge",
        ["trials", *SC, "--methods", "oracle", "--config", "{d}/cfg_turning_radius.yaml", "--out", OUT],
        "'navigator.turning_radius_m'",
    ),
    (
        "plan-costmap-missing",
        ["plan", "--costmap", "{d}/none.npz", "--start", "1,1,0", "--goal", "2,2,0", "--out", OUT],
        "--costmap",
    ),
    (
        "plan-costmap-text",
        ["plan", "--costmap", "{d}/a_file", "--start", "1,1,0", "--goal", "2,2,0", "--out", OUT],
        "--costmap",
    ),
    (
        "plan-costmap-keys",
        ["plan", "--costmap", "{d}/nokeys.npz", "--start", "1,1,0", "--goal", "2,2,0", "--out", OUT],
        "--costmap",
    ),
    (
        "plan-primitives-missing",
        ["plan", *SC, "--oracle", "--primitives", "{d}/none.json", "--out", OUT],
        "--primitives",
    ),
    ("plan-primitives-bad", ["plan", *SC, "--oracle", "--primitives", "{d}/prims.json", "--out", OUT], "--primitives"),
    ("plan-resolution-0", ["plan", *SC, "--oracle", "--resolution", "0", "--out", OUT], "--resolution"),
    ("plan-resolution-nan", ["plan", *SC, "--oracle", "--resolution", "nan", "--out", OUT], "--resolution"),
    ("plan-radius-neg", ["plan", *SC, "--oracle", "--turning-radius", "-1", "--out", OUT], "--turning-radius"),
    ("plan-time-0", ["plan", *SC, "--oracle", "--time-limit", "0", "--out", OUT], "--time-limit"),
    ("plan-unfav-2", ["plan", *SC, "--oracle", "--unfavorable-tau", "2", "--out", OUT], "--unfavorable-tau"),
    ("plan-inflation-neg", ["plan", *SC, "--oracle", "--cost-inflation", "-1", "--out", OUT], "--cost-inflation"),
    ("plan-headings", ["plan", *SC, "--oracle", "--headings", "5", "--out", OUT], "--headings"),
    (
        "plan-config-malformed",
        ["plan", *SC, "--oracle", "--config", "{d}/cfg_malformed.yaml", "--out", OUT],
        "--config",
    ),
    (
        "plan-config-section-list",
        ["plan", *SC, "--oracle", "--config", "{d}/cfg_costmap_list.yaml", "--out", OUT],
        "--config",
    ),
    (
        "plan-config-inf",
        ["plan", *SC, "--oracle", "--config", "{d}/cfg_costmap_inf.yaml", "--out", OUT],
        "'costmap.footprint_padding_m': must be a finite number",
    ),
    ("plan-start-two", ["plan", *SC, "--oracle", "--start", "1,2", "--out", OUT], "--start"),
    # rl
    # campaign
    ("campaign-trials-0", ["campaign", *SC, "--methods", "oracle", "--trials", "0", "--out", OUT], "--trials"),
    ("campaign-seeds-3-1", ["campaign", *SC, "--methods", "oracle", "--seeds", "3-1", "--out", OUT], "--seeds '3-1'"),
    ("campaign-seeds-text", ["campaign", *SC, "--methods", "oracle", "--seeds", "a-b", "--out", OUT], "--seeds"),
    (
        "campaign-retention-missing",
        ["campaign", *SC, "--methods", "oracle", "--retention-scenario", "atlantis", "--out", OUT],
        "--retention-scenario 'atlantis'",
    ),
    ("campaign-no-model", ["campaign", *SC, "--methods", "clp", "--out", OUT], "--model"),
    (
        "campaign-resume-other",
        ["campaign", *SC, "--methods", "oracle", "--resume", "--out", "{d}/other_campaign"],
        "--resume",
    ),
    ("campaign-resume-empty", ["campaign", *SC, "--methods", "oracle", "--resume", "--out", "{d}/empty"], "--resume"),
    ("rl-steps-0", ["rl", "--steps", "0", "--out", OUT], "--steps"),
    (
        "reproduce-config-tree",
        ["reproduce", "--quick", "--config", "{d}/cfg_map_alpha.yaml", "--out", OUT],
        "'map.ema_alpha': reproduce runs its fixed plan",
    ),
    (
        "rl-config-controller-gain",
        ["rl", "--steps", "10", "--config", "{d}/cfg_controller_gain.yaml", "--out", OUT],
        "take only controller.backend",
    ),
    (
        "rl-config-contacts",
        ["rl", "--steps", "10", "--config", "{d}/cfg_contacts_compiled.yaml", "--out", OUT],
        "--config key 'contacts'",
    ),
    ("rl-steps-neg", ["rl", "--steps", "-1", "--out", OUT], "--steps"),
    ("rl-n-steps-1", ["rl", "--steps", "10", "--n-steps", "1", "--out", OUT], "--n-steps"),
    # a rollout buffer of 1e10 steps ran out of memory
    (
        "rl-n-steps-above-steps",
        ["rl", "--steps", "64", "--n-steps", "9999999999", "--out", OUT],
        "--n-steps 9999999999",
    ),
    ("rl-batch-1", ["rl", "--steps", "10", "--batch-size", "1", "--out", OUT], "--batch-size"),
    ("rl-epochs-0", ["rl", "--steps", "10", "--epochs", "0", "--out", OUT], "--epochs"),
    ("rl-noise-neg", ["rl", "--steps", "10", "--start-noise", "-1", "--out", OUT], "--start-noise"),
    ("rl-episode-0", ["rl", "--steps", "10", "--max-episode-s", "0", "--out", OUT], "--max-episode-s"),
    ("rl-episode-nan", ["rl", "--steps", "10", "--max-episode-s", "nan", "--out", OUT], "--max-episode-s"),
    ("rl-map-no-model", ["rl", "--steps", "10", "--env", "Go2TerrainMap-v0", "--out", OUT], "--model"),
    (
        "rl-model-truncated",
        ["rl", "--steps", "10", "--env", "Go2TerrainMap-v0", "--model", "{d}/truncated.pt", "--out", OUT],
        "--model",
    ),
    ("rl-env", ["rl", "--steps", "10", "--env", "CartPole-v1", "--out", OUT], "--env"),
    # world, bench
    ("world-view-0", ["world", *SC, "--view-size", "0", "10", "--out", OUT], "--view-size"),
    ("world-view-huge", ["world", *SC, "--view-size", "100000", "10", "--out", OUT], "--view-size"),
    ("bench-component", ["bench", "warp", "--out", "{out}.json"], "component"),
    ("bench-repeats-0", ["bench", "world", "--repeats", "0", "--out", "{out}.json"], "--repeats"),
    # stream
    ("stream-seeds-text", ["stream", "--synthetic", "--seeds", "a-b", "--out", OUT], "--seeds"),
    ("stream-seeds-empty", ["stream", "--synthetic", "--seeds", ",", "--out", OUT], "--seeds"),
    ("stream-anchor-0", ["stream", "--synthetic", "--anchor-fraction", "0", "--out", OUT], "--anchor-fraction"),
    ("stream-anchor-big", ["stream", "--synthetic", "--anchor-fraction", "1.5", "--out", OUT], "--anchor-fraction"),
    ("stream-orders-0", ["stream", "--synthetic", "--stream-orders", "0", "--out", OUT], "--stream-orders"),
    ("stream-data-missing", ["stream", "--data", "{d}/none", "--out", OUT], "--data"),
    ("stream-recording-missing", ["stream", "--recording", "{d}/none", "--out", OUT], "--recording"),
    ("stream-two-sources", ["stream", "--data", "{d}/good", "--synthetic", "--out", OUT], "--synthetic"),
    (
        "stream-config-malformed",
        ["stream", "--synthetic", "--config", "{d}/cfg_malformed.yaml", "--out", OUT],
        "--config",
    ),
    (
        "stream-config-nan",
        ["stream", "--synthetic", "--config", "{d}/cfg_continual_nan.yaml", "--out", OUT],
        "'continual.lambda_e': must be a finite number",
    ),
    ("stream-scenario", ["stream", "--scenario", "nowhere", "--synthetic", "--out", OUT], "scenario 'nowhere'"),
    # a negative seed reached numpy after the initial fit; repeated seeds would count one run twice
    ("stream-seeds-negative", ["stream", "--synthetic", "--seeds", "-1", "--out", OUT], "--seeds '-1'"),
    ("stream-seeds-repeated", ["stream", "--synthetic", "--seeds", "42,42", "--out", OUT], "--seeds '42,42'"),
    ("stream-seeds-backwards", ["stream", "--synthetic", "--seeds", "46-42", "--out", OUT], "--seeds '46-42'"),
    ("stream-order-empty", ["stream", *SC, "--order", ",", "--out", OUT], "--order ','"),
    ("stream-order-repeated", ["stream", *SC, "--order", "ice,ice", "--out", OUT], "--order 'ice,ice'"),
    ("stream-order-unknown", ["stream", *SC, "--order", "mud", "--out", OUT], "--order: stream order names"),
    ("stream-order-unused", ["stream", "--synthetic", "--order", "ice", "--out", OUT], "--order applies to"),
    (
        "stream-initial-unused",
        ["stream", "--synthetic", "--initial-surface", "ice", "--out", OUT],
        "--initial-surface applies to",
    ),
    ("stream-initial-unknown", ["stream", *SC, "--initial-surface", "mud", "--out", OUT], "--initial-surface:"),
    # the report would name another world than the recording's
    (
        "stream-scenario-not-recorded",
        ["stream", "--data", "{d}/recorded", "--scenario", "stream_gentle", "--out", OUT],
        "was recorded in 'stream'",
    ),
    ("stream-recording-json-bad", ["stream", "--data", "{d}/recorded_bad", "--out", OUT], "recording.json"),
    # reproduce
    ("reproduce-workers-0", ["reproduce", "--quick", "--workers", "0", "--out", OUT], "--workers"),
    ("reproduce-seed-neg", ["reproduce", "--quick", "--seed", "-1", "--out", OUT], "--seed"),
]
