"""Do learned trees win levels they never saw?  One tree per perception on a generator family.

    python bench/generalise.py --quick                      # testbed 3, 3 perceptions, small
    python bench/generalise.py --family testbed3 --perceptions paper,derived,field3 \\
        --train 10 --unseen 100 --budget 40000 --budget 9m

Per ``--family`` (``examples/generated/FAMILY.yaml``) and perception (``btc learn
--perception``, docs/platformer.md "Perceptions"): one tree learned with the real CLI on the
training seeds (``@100-...``, ``--curriculum 2 --guard``), validated on 20 more (``@500-519``),
then played on ``--unseen`` seeds given neither as training nor as validation (``@1000-...``).
Every run has the same seed and budget.  The table gives training, validation and unseen wins,
the tree's nodes, the episodes the run played and its wall time.

Run it with btc installed (``pip install .``): the runs start ``python -m btc`` in a scratch
folder outside the checkout, so they use the installed (compiled) engine.  The machine is
shared and noisy: the wall times are what one run measured; with an episode budget the trees
and the episode counts are exact (a run stopped by a time budget is not: its header says
``stopped: budget``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from learn_real import header  # bench/ is the script's folder: on the import path

ROOT = Path(__file__).resolve().parent.parent
BTC = [sys.executable, "-m", "btc"]

#: What each run plays, in one process (faster than one ``btc run`` per level).
PLAY = """\
import json, sys
import btc
from btc.stdlib.platformer import vocabulary, run_episode
from btc.stdlib.platformer.levels import load_spec
tree = btc.compile(open(sys.argv[1]).read(), vocabularies=[vocabulary])
for spec in sys.argv[2:]:
    print(json.dumps({"level": spec, "status": run_episode(tree, load_spec(spec)).status}))
"""


def learn(family: Path, perception: str, args, scratch: Path) -> dict:
    out = scratch / f"{family.stem}-{perception}.bt"
    train = f"{family}@100-{99 + args.train}"
    command = [
        *BTC, "learn", train, "--validate", f"{family}@500-{499 + args.validate}",
        "--curriculum", "2", "--guard", "--perception", perception, "--seed", str(args.seed),
        "--workers", str(args.workers), "-q", "--no-timing", "-o", str(out),
    ]  # fmt: skip
    for budget in args.budget:
        command += ["--budget", budget]
    start = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, cwd=scratch)
    wall = time.perf_counter() - start
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"btc learn failed: {proc.stderr[-2000:]}")
    h = header(out.read_text(encoding="utf-8"))
    unseen = [f"{family}@{s}" for s in range(1000, 1000 + args.unseen)]
    played = subprocess.run(
        [sys.executable, "-c", PLAY, str(out), *unseen], capture_output=True, text=True,
        cwd=scratch,
    )  # fmt: skip
    if played.returncode != 0:
        raise RuntimeError(played.stderr[-2000:])
    wins = sum(json.loads(line)["status"] == "win" for line in played.stdout.splitlines())
    return {
        "perception": perception,
        "training": h["training"].removeprefix("won ").removesuffix(" levels"),
        "validation": h.get("validation", "-")
        .split(" (")[0]
        .removeprefix("won ")
        .removesuffix(" levels"),
        "unseen": wins,
        "nodes": h["tree size"].rsplit(", ", 1)[1].split()[0],
        "episodes": h["episodes"].split()[0],
        "stopped": h.get("rules added", "").rpartition("stopped: ")[2],
        "wall": wall,
        "tree": str(out),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--family", action="append", help="generator family (default testbed3)")
    parser.add_argument("--perceptions", default="paper,derived,field3")
    parser.add_argument("--train", type=int, default=10, help="training seeds 100-...")
    parser.add_argument("--validate", type=int, default=20, help="validation seeds 500-...")
    parser.add_argument("--unseen", type=int, default=100, help="unseen seeds 1000-...")
    parser.add_argument("--budget", action="append", help="btc learn --budget (repeatable)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="4 training, 5 validation and 20 unseen seeds, budget 4000 episodes",
    )
    args = parser.parse_args()
    if args.quick:
        args.train, args.validate, args.unseen = 4, 5, 20
        args.budget = args.budget or ["4000"]
    args.budget = args.budget or ["40000", "9m"]
    families = args.family or ["testbed3"]
    perceptions = [p.strip() for p in args.perceptions.split(",") if p.strip()]
    scratch = Path(tempfile.mkdtemp(prefix="btc-generalise-"))
    print(
        f"\nGeneralisation per perception: learn on {args.train} seeds (100-...), validate on "
        f"{args.validate} (500-...), play {args.unseen} unseen (1000-...); seed {args.seed}, "
        f"budget {' '.join(args.budget)}, {args.workers} worker(s); trees in {scratch}\n"
    )
    print("| family | perception | training won | validation won | unseen won | nodes "
          "| episodes | stopped | wall s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for name in families:
        family = ROOT / "examples" / "generated" / f"{name}.yaml"
        for perception in perceptions:
            r = learn(family, perception, args, scratch)
            print(f"| {name} | {perception} | {r['training']} | {r['validation']} | "
                  f"{r['unseen']}/{args.unseen} | {r['nodes']} | {r['episodes']} | "
                  f"{r['stopped']} | {r['wall']:.0f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
