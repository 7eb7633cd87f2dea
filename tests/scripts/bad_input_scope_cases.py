"""Bad-input cases of flags given where they do nothing (:mod:`scripts.argcheck_scope`): each
would run and succeed without the flag. The same placeholders as :mod:`tests.scripts.bad_input_cases`;
the other side of each rule (the flag where it applies passes) is in
:mod:`tests.scripts.test_argcheck_scope`."""

from tests.scripts.bad_input_command_cases import OUT, SC

SCOPE_CASES = [
    ("stream-anchor-unused", ["stream", "--synthetic", "--anchor-fraction", "0.3", "--out", OUT], "--anchor-fraction"),
    (
        "stream-anchor-has-anchor",
        ["stream", "--data", "{d}/with_anchor", "--anchor-fraction", "0.3", "--out", OUT],
        "with_anchor/anchor exists",
    ),
    ("plan-time-lattice", ["plan", *SC, "--oracle", "--time-limit", "2", "--out", OUT], "--time-limit applies to"),
    (
        "plan-resolution-costmap",
        [
            "plan",
            "--costmap",
            "{d}/costmap.npz",
            "--resolution",
            "0.2",
            "--start",
            "1,1,0",
            "--goal",
            "2,2,0",
            "--out",
            OUT,
        ],
        "--resolution applies to --oracle",
    ),
    (
        "plan-unfav-costmap",
        [
            "plan",
            "--costmap",
            "{d}/costmap.npz",
            "--unfavorable-tau",
            "0.3",
            "--start",
            "1,1,0",
            "--goal",
            "2,2,0",
            "--out",
            OUT,
        ],
        "--unfavorable-tau applies to --oracle",
    ),
    (
        "plan-primitives-sampling",
        ["plan", *SC, "--oracle", "--planner", "bitstar", "--primitives", "{d}/lattice.json", "--out", OUT],
        "--primitives applies to --planner lattice",
    ),
    (
        "plan-headings-sampling",
        ["plan", *SC, "--oracle", "--planner", "rrtstar", "--headings", "8", "--out", OUT],
        "--headings applies to --planner lattice",
    ),
    (
        "plan-radius-with-file",
        ["plan", *SC, "--oracle", "--primitives", "{d}/lattice.json", "--turning-radius", "1", "--out", OUT],
        "--turning-radius applies to generated primitives",
    ),
    (
        "trials-model-unused",
        ["trials", *SC, "--methods", "naive,oracle", "--model", "{model}", "--out", OUT],
        "--model applies to the learned methods",
    ),
    (
        "trials-weights-unused",
        ["trials", *SC, "--methods", "naive,oracle", "--weights", "sim", "--out", OUT],
        "--weights applies to the learned methods",
    ),
    (
        "trials-paper-unused",
        ["trials", *SC, "--methods", "oracle", "--paper", "--out", OUT],
        "--fusion/--paper applies to the learned methods",
    ),
    (
        "campaign-fusion-unused",
        ["campaign", *SC, "--methods", "naive", "--fusion", "ema", "--out", OUT],
        "--fusion/--paper applies to the learned methods",
    ),
    (
        "campaign-model-unused",
        ["campaign", *SC, "--methods", "oracle", "--model", "{model}", "--out", OUT],
        "--model applies to the learned methods",
    ),
    (
        "campaign-retention-unused",
        ["campaign", *SC, "--methods", "oracle", "--retention-trials", "2", "--out", OUT],
        "--retention-trials applies with --retention-scenario",
    ),
    (
        "walk-seed-unused",
        ["walk", *SC, "--cmd", "0.5,0,0", "--duration", "1", "--no-foot-sensor", "--seed", "3", "--out", OUT],
        "--seed applies to --random-commands",
    ),
    (
        "bench-controller-unused",
        ["bench", "planning", "--controller", "compiled", "--out", "{out}.json"],
        "--controller applies to the components walk",
    ),
    ("rl-model-unused", ["rl", "--steps", "10", "--model", "{model}", "--out", OUT], "--model applies to --env"),
]
