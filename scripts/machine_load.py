"""What else the machine did while a benchmark ran, measured rather than assumed.

Issue 22's speed targets hold "on an otherwise idle machine", and on a shared or virtual
machine the same code's real-time factors move with what runs beside it. ``go2trav bench``
records, for every component and for the whole run, two figures read from the operating
system before and after (through psutil):

* ``steal_s``: CPU time the hypervisor gave to other virtual machines while this one wanted
  it, summed over the machine's CPUs (Linux's ``steal`` column of ``/proc/stat``; ``None``
  where the platform does not report it);
* ``other_cpu_s``: CPU time that every process other than this benchmark (and the children it
  waited for) used, summed over CPUs, and ``other_cores_busy``, that time per second of wall
  time: 0 on an idle machine, about 1 when another job kept one core busy throughout.

A run with ``steal_s`` and ``other_cores_busy`` near 0 ran on an otherwise idle machine; one
with either large measures the neighbours as much as the code.

Example::

    before = load_sample()
    ...  # the measurement
    machine_load = load_between(before, load_sample())
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

#: the columns of psutil.cpu_times() that are not this machine's own work: idle time, waiting
#: for I/O, time taken by the hypervisor, and guest time (Linux counts it in user and nice too)
_NOT_BUSY = ("idle", "iowait", "steal", "guest", "guest_nice")


@dataclass(frozen=True)
class LoadSample:
    """One reading: wall clock, the machine's busy and stolen CPU time, this process's CPU time (s)."""

    wall_s: float
    busy_s: float
    steal_s: float | None
    own_cpu_s: float


def load_sample() -> LoadSample:
    """Read the machine's CPU times (all CPUs summed) and this process's (with its waited-for children)."""
    import psutil  # here, not at import: scripts.bench_targets prints the tables without it

    t = psutil.cpu_times()
    fields = t._asdict()
    busy = sum(v for k, v in fields.items() if k not in _NOT_BUSY)
    own = os.times()
    own_cpu = own.user + own.system + own.children_user + own.children_system
    return LoadSample(time.perf_counter(), float(busy), fields.get("steal"), float(own_cpu))


def load_between(before: LoadSample, after: LoadSample) -> dict[str, float | int | None]:
    """The machine's load between two readings, as ``go2trav bench`` stores it (``machine_load``).

    ``other_cpu_s`` is the machine's busy CPU time less this process's, never below 0 (the two
    clocks count in different steps: the system's in ticks of about 10 ms).
    """
    import psutil

    wall = after.wall_s - before.wall_s
    other = max(0.0, (after.busy_s - before.busy_s) - (after.own_cpu_s - before.own_cpu_s))
    steal = None if before.steal_s is None or after.steal_s is None else max(0.0, after.steal_s - before.steal_s)
    return {
        "wall_s": round(wall, 3),
        "steal_s": None if steal is None else round(steal, 2),
        "other_cpu_s": round(other, 2),
        "other_cores_busy": round(other / wall, 3) if wall > 0 else None,
        "cpu_count": psutil.cpu_count(),
        "load_avg_1min_after": round(psutil.getloadavg()[0], 2),
    }


def load_summary(load: dict) -> str:
    """One line for a report: ``steal 0.01 s, other processes 0.4 CPU s (0.02 cores busy), 2 CPUs``."""
    steal = "steal not reported" if load.get("steal_s") is None else f"steal {load['steal_s']:g} s"
    busy = load.get("other_cores_busy")
    cores = "" if busy is None else f" ({busy:g} cores busy on average)"
    return f"{steal}, other processes {load['other_cpu_s']:g} CPU s{cores}, {load['cpu_count']} CPUs"
