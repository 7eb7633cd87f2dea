"""scripts.machine_load: the CPU time other processes use is counted as theirs, not the bench's."""

import subprocess
import sys
import time

from scripts.machine_load import LoadSample, load_between, load_sample, load_summary

_SPIN = """
import time, sys
sys.stdin.readline()  # spin only once the parent has taken its first sample
t0 = time.process_time()
while time.process_time() - t0 < 0.4:
    pass
print("spun", flush=True)
sys.stdin.readline()
"""


def test_a_neighbour_spinning_is_counted_as_other_cpu_and_our_own_work_is_not():
    child = subprocess.Popen([sys.executable, "-c", _SPIN], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        before = load_sample()
        child.stdin.write("go\n")
        child.stdin.flush()
        assert child.stdout.readline().strip() == "spun"  # 0.4 s of its CPU time, not yet waited for
        after = load_sample()
    finally:
        child.communicate("\n", timeout=30)
    assert load_between(before, after)["other_cpu_s"] >= 0.3
    # this process's own spinning is in the machine's busy time (ticks of ~10 ms), and is ours
    before = load_sample()
    t0 = time.process_time()
    while time.process_time() - t0 < 0.5:
        pass
    after = load_sample()
    assert after.own_cpu_s - before.own_cpu_s >= 0.45  # os.times() counts in ticks of ~10 ms
    assert after.busy_s - before.busy_s >= after.own_cpu_s - before.own_cpu_s - 0.05
    # the CPUs give at most cpu_count seconds per wall second; ours are not the others'
    load = load_between(before, after)
    own = after.own_cpu_s - before.own_cpu_s
    assert load["other_cpu_s"] <= load["cpu_count"] * load["wall_s"] - own + 0.1


def test_load_between_subtracts_the_own_cpu_and_never_goes_below_zero():
    a = LoadSample(wall_s=10.0, busy_s=100.0, steal_s=5.0, own_cpu_s=1.0)
    b = LoadSample(wall_s=12.0, busy_s=103.0, steal_s=5.5, own_cpu_s=2.5)
    load = load_between(a, b)
    assert load["wall_s"] == 2.0 and load["steal_s"] == 0.5
    assert load["other_cpu_s"] == 1.5 and load["other_cores_busy"] == 0.75
    # the system counts in ticks: a reading that lags our own clock is clamped at 0
    c = LoadSample(wall_s=12.0, busy_s=101.9, steal_s=None, own_cpu_s=3.0)
    load = load_between(a, c)
    assert load["other_cpu_s"] == 0.0 and load["steal_s"] is None
    assert load_summary(load).startswith("steal not reported, other processes 0 CPU s (0 cores busy on average)")
