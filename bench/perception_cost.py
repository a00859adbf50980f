"""What a perception costs per tick: the learner's traced episodes with each condition set.

    python bench/perception_cost.py            # 20 testbed-3 family levels, 3 repeats
    python bench/perception_cost.py --quick    # 5 levels, 1 repeat

A traced episode (``run_episode(..., trace=True)``, what the learner plays for every rule it
looks for) records the perception's mask before every tick (``context.play_episode``:
``observe`` for the receptive fields, ``perceive`` with the derived conditions).  The same tree
(examples/mario.bt) plays the same levels (``examples/generated/testbed3.yaml@100-...``) once
untraced and once traced per perception; the table gives the traced episode's time per tick and
the trace's share of it (traced minus untraced, per tick: the mask and the recorded x, y, keys
and fitness, the same for every perception), each against the paper's 52.  Run it
with the compiled engine installed (``pip install .``, from a folder outside the checkout): from
the source tree the pure-Python fallback is measured.  The best of ``--repeat`` runs is kept;
the machine is shared, so the ratios are the figures to read, not the microseconds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FAMILY = ROOT / "examples" / "generated" / "testbed3.yaml"
PERCEPTIONS = ("paper", "field3", "field4", "derived", "derived+paper")


def best_time(tree, levels, trace: bool, repeat: int) -> tuple[float, int]:
    from btc.stdlib.platformer.episode import run_episode

    best = float("inf")
    ticks = 0
    for _ in range(repeat):
        ticks = 0
        start = time.perf_counter()
        for level in levels:
            ticks += run_episode(tree, level, trace=trace).ticks
        best = min(best, time.perf_counter() - start)
    return best, ticks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="5 levels, 1 repeat")
    args = parser.parse_args()
    if args.quick:
        args.levels, args.repeat = 5, 1

    from btc.stdlib.platformer import slow_engine_note, vocabulary
    from btc.stdlib.platformer.levels import load_spec

    import btc

    slow = slow_engine_note()
    if slow is not None:
        print(f"note: {slow}", file=sys.stderr)
    tree = btc.compile((ROOT / "examples" / "mario.bt").read_text(), vocabularies=[vocabulary])
    levels = [load_spec(f"{FAMILY}@{seed}") for seed in range(100, 100 + args.levels)]
    plain, ticks = best_time(tree, levels, False, args.repeat)
    print(
        f"\nPer-tick cost of the trace masks: examples/mario.bt on {args.levels} testbed-3 "
        f"family levels ({ticks} ticks), best of {args.repeat}; untraced "
        f"{1e6 * plain / ticks:.2f} us/tick\n"
    )
    print("| perception | conditions | traced us/tick | ratio | trace us/tick | ratio |")
    print("|---|---|---|---|---|---|")
    base: tuple[float, float] | None = None
    for name in PERCEPTIONS:
        seen = [level.perceived(name) for level in levels]
        traced, traced_ticks = best_time(tree, seen, True, args.repeat)
        assert traced_ticks == ticks  # the perception never changes the play
        per_tick = traced / ticks
        mask = max(traced - plain, 0.0) / ticks
        if base is None:
            base = (per_tick, mask)
        print(
            f"| {name} | {len(seen[0].conditions)} | {1e6 * per_tick:.2f} | "
            f"{per_tick / base[0]:.2f} | {1e6 * mask:.2f} | "
            f"{mask / base[1] if base[1] else float('nan'):.2f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
