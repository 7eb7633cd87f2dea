"""Self-time table of a py-spy profile (raw / collapsed-stack output), for docs/performance.md.

Example::

    py-spy record -r 250 --nonblocking -f raw -o walk.txt -- \\
        python -m scripts.cli bench locomotion --repeats 3 --out /tmp/bench.json
    python -m scripts.bench_profile walk.txt --under Go2Session.tick --top 10

Each line of py-spy's raw format is ``frame;frame;...;frame COUNT``. Only stacks that pass
through a frame containing ``--under`` count; a function's self time is the share of those
samples in which it is the innermost frame (lines of one function are summed). ``--parts A B``
adds each part's inclusive share: the samples whose stack passes through a frame containing
``A`` (the tables of parts in docs/performance.md)::

    python -m scripts.bench_profile cl.txt --under run_trial --parts "render (" on_frame _replan
"""

from __future__ import annotations

import argparse
import re
from collections import Counter
from pathlib import Path

from scripts.errors import run_entry_point


def _stacks(path: str | Path, under: str):
    """(frames, samples) of every stack of the profile that passes through a frame containing ``under``."""
    for line in Path(path).read_text().splitlines():
        if not line.strip():
            continue
        stack, n = line.rsplit(" ", 1)
        frames = stack.split(";")
        if any(under in f for f in frames):
            yield frames, int(n)


def self_time(path: str | Path, under: str) -> tuple[int, Counter]:
    """(samples under ``under``, Counter of innermost function -> samples)."""
    counts: Counter = Counter()
    total = 0
    for frames, n in _stacks(path, under):
        total += n
        counts[re.sub(r":\d+\)$", ")", frames[-1])] += n
    return total, counts


def inclusive(path: str | Path, under: str, parts: list[str]) -> tuple[int, Counter]:
    """(samples under ``under``, Counter of part -> samples whose stack has a frame containing it)."""
    counts: Counter = Counter()
    total = 0
    for frames, n in _stacks(path, under):
        total += n
        for part in parts:
            if any(part in f for f in frames):
                counts[part] += n
    return total, counts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("profile", help="py-spy raw output (-f raw)")
    parser.add_argument("--under", default="<module>", help="count only stacks through this frame")
    parser.add_argument("--top", type=int, default=10)
    parser.add_argument("--parts", nargs="*", default=[], help="also print these frames' inclusive shares")
    args = parser.parse_args(argv)
    total, counts = self_time(args.profile, args.under)
    if not total:
        raise SystemExit(f"no samples under {args.under!r} in {args.profile}")
    print(f"{total} samples under {args.under}\n\n| share | function |\n| ---: | --- |")
    for name, n in counts.most_common(args.top):
        print(f"| {100 * n / total:.1f} % | `{name}` |")
    if args.parts:
        _, parts = inclusive(args.profile, args.under, args.parts)
        print("\n| inclusive share | part |\n| ---: | --- |")
        for part in args.parts:
            print(f"| {100 * parts[part] / total:.1f} % | `{part}` |")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_entry_point(main))
