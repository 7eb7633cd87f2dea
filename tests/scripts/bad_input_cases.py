"""The bad-input table of :mod:`tests.scripts.test_bad_inputs`: (id, argv, text the single
stderr line must contain) per case. Here the cases that any command meets (argparse's own errors,
the experiment tree, scenario files, ``--out``, empty values); each command's own flags are in
:mod:`tests.scripts.bad_input_command_cases`, flags given where they do nothing in
:mod:`tests.scripts.bad_input_scope_cases`. ``{out}`` is the test's ``--out``, ``{d}`` the folder
of prepared bad inputs and ``{model}`` a valid checkpoint."""

from tests.scripts.bad_input_command_cases import COMMAND_CASES, OUT, SC
from tests.scripts.bad_input_scope_cases import SCOPE_CASES

# (id, argv, text the single stderr line must contain)
SHARED_CASES = [
    # argparse's own errors, one line
    ("unknown-command", ["nosuch"], "invalid choice"),
    ("missing-required", ["collect", "--out", OUT], "--minutes"),
    ("not-a-number", ["collect", "--minutes", "abc", "--out", OUT], "--minutes"),
    ("missing-value", ["train", "--out", OUT, "--data"], "--data"),
    (
        "exclusive",
        ["walk", "--friction", "1", "--scenario", "quick", "--cmd", "0,0,0", "--duration", "1", "--out", OUT],
        "--scenario",
    ),
    ("walk-no-cmd", ["walk", "--friction", "1", "--duration", "1", "--out", OUT], "--cmd"),
    (
        "walk-controller-unknown",
        ["walk", "--friction", "1", "--cmd", "0,0,0", "--duration", "1", "--controller", "fortran", "--out", OUT],
        "--controller",
    ),
    (
        "walk-config-controller-unknown",
        [
            "walk",
            "--friction",
            "1",
            "--cmd",
            "0,0,0",
            "--duration",
            "1",
            "--config",
            "{d}/cfg_controller.yaml",
            "--out",
            OUT,
        ],
        "'controller': backend must be one of",
    ),
    (
        "walk-config-grf-backend-unknown",
        ["walk", "--friction", "1", "--cmd", "0,0,0", "--duration", "1", "--config", "{d}/cfg_grf_backend.yaml"]
        + ["--out", OUT],
        "'contacts.grf': GrfConfig.backend must be one of",
    ),
    ("bad-choice", ["collect", "--backbone", "vgg", "--minutes", "1", "--out", OUT], "--backbone"),
    # scenarios
    ("scenario-unknown", ["collect", "--scenario", "nowhere", "--minutes", "1", "--out", OUT], "scenario 'nowhere'"),
    ("scenario-missing", ["collect", "--scenario", "{d}/none.yaml", "--minutes", "1", "--out", OUT], "does not exist"),
    ("scenario-not-utf8", ["world", "--scenario", "{d}/notutf8.yaml", "--out", OUT], "not UTF-8"),
    ("scenario-huge", ["world", "--scenario", "{d}/huge.yaml", "--out", OUT], "'size'"),
    ("scenario-yaml11-1e9", ["world", "--scenario", "{d}/fric1e9.yaml", "--out", OUT], "surfaces.ice.friction"),
    ("scenario-friction-1e9", ["world", "--scenario", "{d}/fricbig.yaml", "--out", OUT], "surfaces.ice.friction"),
    (
        "scenario-friction-0",
        ["collect", "--scenario", "{d}/fric0.yaml", "--minutes", "1", "--out", OUT],
        "surfaces.ice.friction",
    ),
    (
        "scenario-start-by-wall",
        ["walk", "--scenario", "{d}/wall.yaml", "--duration", "1", "--cmd", "0,0,0", "--out", OUT],
        "'start'",
    ),
    (
        "scenario-start-at-edge",
        ["trials", "--scenario", "{d}/edge.yaml", "--methods", "oracle", "--out", OUT],
        "'start'",
    ),
    ("scenario-goal-footprint", ["plan", "--scenario", "{d}/goalyaw.yaml", "--oracle", "--out", OUT], "'goal'"),
    (
        "scenario-malformed",
        ["map", "--scenario", "{d}/malformed.yaml", "--model", "{model}", "--minutes", "1", "--out", OUT],
        "not valid YAML",
    ),
    ("scenario-top-list", ["rl", "--scenario", "{d}/toplist.yaml", "--steps", "10", "--out", OUT], "<top level>"),
    ("scenario-nan-size", ["world", "--scenario", "{d}/nansize.yaml", "--out", OUT], "size"),
    ("scenario-unknown-surface", ["world", "--scenario", "{d}/unknownsurf.yaml", "--out", OUT], "patches[0].surface"),
    # a falsy non-list read as "no patches": the world was built without them
    (
        "scenario-patches-zero",
        ["world", "--scenario", "{d}/patches0.yaml", "--out", OUT],
        "'patches' = 0: must be a list",
    ),
    # --out
    ("out-is-file", ["collect", *SC, "--minutes", "1", "--out", "{d}/a_file"], "--out"),
    ("out-under-file", ["world", *SC, "--out", "{d}/a_file/sub"], "--out"),
    ("out-read-only", ["train", "--data", "{d}/good", "--out", "/proc/go2trav_out"], "--out"),
    ("out-not-empty", ["world", *SC, "--out", "{d}/nonempty"], "--out"),
    ("out-not-empty-train", ["train", "--data", "{d}/good", "--out", "{d}/nonempty"], "--out"),
    ("out-overwrite-input-inside", ["train", "--data", "{d}/good", "--overwrite", "--out", "{d}"], "--data"),
    ("out-is-file-map", ["map", *SC, "--model", "{model}", "--minutes", "1", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-trials", ["trials", *SC, "--methods", "oracle", "--out", "{d}/a_file"], "--out"),
    (
        "out-is-file-walk",
        ["walk", "--friction", "1", "--duration", "1", "--cmd", "0,0,0", "--out", "{d}/a_file"],
        "--out",
    ),
    ("out-is-file-plan", ["plan", *SC, "--oracle", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-rl", ["rl", "--steps", "10", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-stream", ["stream", "--synthetic", "--out", "{d}/a_file"], "--out"),
    ("out-is-file-reproduce", ["reproduce", "--quick", "--out", "{d}/a_file"], "--out"),
    ("out-not-empty-reproduce", ["reproduce", "--quick", "--out", "{d}/nonempty"], "--out"),
    ("out-bench-is-folder", ["bench", "world", "--out", "{d}/empty"], "--out"),
    ("out-bench-under-file", ["bench", "world", "--out", "{d}/a_file/b.json"], "--out"),
    # an empty value read as "not given" (plan planned on the defaults) or, for a path, as "."
    ("empty-value-costmap", ["plan", *SC, "--oracle", "--costmap", "", "--out", OUT], "argument --costmap: must not"),
    ("empty-value-start", ["plan", *SC, "--oracle", "--start", " ", "--out", OUT], "argument --start: must not"),
    ("empty-value-scenario", ["plan", "--oracle", "--scenario", "", "--out", OUT], "argument --scenario: must not"),
    ("empty-value-out", ["world", *SC, "--out", ""], "argument --out: must not be empty"),
    (  # and from a run's config.yaml, whose args are the flags' defaults
        "empty-value-config-args",
        ["collect", *SC, "--minutes", "0.1", "--config", "{d}/cfg_args_empty.yaml", "--out", OUT],
        "--config key 'args.session_id' (--session-id): must not be empty",
    ),
    # a --config's tree: what the flags refuse, it refuses too, before any work
    (
        "config-retention-scenario",
        ["campaign", *SC, "--config", "{d}/cfg_retention.yaml", "--out", OUT],
        "--retention-scenario 'atlantis' (campaign.retention_scenario)",
    ),
    ("config-no-seeds", ["campaign", *SC, "--config", "{d}/cfg_no_seeds.yaml", "--out", OUT], "seeds"),
    (
        "config-max-time-nan",
        ["trials", *SC, "--config", "{d}/cfg_max_time.yaml", "--out", OUT],
        "--config key 'trials.max_time_s': must be a finite number",
    ),
]

CASES = SHARED_CASES + COMMAND_CASES + SCOPE_CASES
