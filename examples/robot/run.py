"""Run the pick-and-place tree in the simulated world (docs/tutorial.md).

    python examples/robot/run.py [--trace run.jsonl] [--show TICK]

Prints what the robot did; ``--trace`` records a replay file for ``btc render --highlight``,
``--show K`` prints the tree's statuses on tick K.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # btc_robot, without installing the package

from btc_robot import World, vocabulary  # noqa: E402

import btc  # noqa: E402
from btc.trace import Recorder, status_text  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trace", metavar="RUN.jsonl", help="write a replay file")
    parser.add_argument("--show", type=int, metavar="TICK", help="print the statuses of a tick")
    parser.add_argument("--max-ticks", type=int, default=200)
    args = parser.parse_args(argv)

    path = HERE / "pick_and_place.bt"
    module = btc.parse(path.read_text(), filename=str(path))
    tree = btc.compile(module, [vocabulary], trace=True)
    recorder = Recorder(args.trace) if args.trace else None
    if recorder is not None:
        tree.observe(recorder)
    world = World()
    status = None
    try:
        for _ in range(args.max_ticks):
            world.time += 1
            status = tree.tick(world)
            if tree.last_record.halted:
                world.log.append(f"t={world.time}: halted {', '.join(tree.last_record.halted)}")
            if args.show == world.time:
                print(f"tick {world.time}:")
                print(status_text(tree))
            if status is btc.SUCCESS and world.objects["cup"] == "bin":
                break
    finally:
        if recorder is not None:
            recorder.close()
    print(
        f"{status.name} after {world.time} ticks; cup in the {world.objects['cup']}, "
        f"battery {world.battery}"
    )
    for line in world.log:
        print("  " + line)
    return 0 if world.objects["cup"] == "bin" else 1


if __name__ == "__main__":
    sys.exit(main())
