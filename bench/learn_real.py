"""Learning on real and generated levels (issue 8): does `btc learn` finish them, and do its
trees win levels they never saw?

    python bench/learn_real.py real    [--budget 10m] [--jobs 2] [--workers 1]
    python bench/learn_real.py general [--train 10] [--unseen 100] [--budget 10m]
    python bench/learn_real.py harder  [--budget 5000] [--seeds 3]
    python bench/learn_real.py demo    [--agent astar] [--train 10] [--unseen 100] [--budget 5m]
                                       [--guard] [--dagger ROUNDS]
    python bench/learn_real.py field   [--unseen 100]

``real``: every sample level of the Mario AI Framework in ``../shared/platformer/levels/``
(``--levels DIR``), learned alone with ``btc learn LEVEL --budget B`` (a real CLI run, so the
figures include start-up and the final anti-bloat pass); ``--jobs`` levels run at once, each
with ``--workers`` evaluation processes.  Per level: won, fitness, distance, episodes, ticks
simulated, wall time, tree size, and where it is stuck.

``general``: per testbed kind, one tree learned on ``--train`` generated levels
(``examples/generated/testbedK.yaml@100-...``, curriculum 2, ``--guard``) with validation on
20 more seeds, then played on ``--unseen`` seeds it never saw (1000-...).

``harder``: the paper's greedy + GP learner against the pure-GP baseline on the harder
testbeds (``examples/testbed4.yaml``, ``testbed5.yaml``: notch-like generated maps; and real
sample levels, ``--harder-real``, default ore/lvl-1 and notch/lvl-902), same episode budget,
``--seeds`` learner seeds, ``--jobs`` runs at once: win rate and episodes to win.

``demo`` (issue 10): per testbed kind, the ``--agent`` (default the planning agent) plays the
``--train`` training seeds with ``btc play --record``; one tree is learned from those
demonstrations (``btc learn --demo``) and one from scratch on the same levels, same budget;
both are played on the ``--unseen`` seeds (``--guard``: both runs validate on seeds 500-519
with ``btc learn --guard``).  "episodes to F" is where each run's ``--log`` first
reached F, the lower of the runs' final training fitness: the cost of reaching the same
fitness.  ``--dagger ROUNDS`` adds a third run, ``--demo ... --dagger ROUNDS`` (issue 23): the
planner relabels the states the imitation tree visits; "start fitness" is the training fitness
of the tree the refinement starts from (the imitation tree, or the best DAgger round's).

``field``: hand-written trees (examples/mario.bt, bench/trees/testbed3-field*.bt) on the
testbed-3 family seen through the paper's 5x5 field and through a 7x7 one (the family's
``observation: {radius: 3}``): how much of the family any reactive tree over the field's
conditions can be expected to win.

Each part prints a Markdown table (bench/README.md keeps a copy).  The machines are shared and
noisy: the wall times are what one run measured; the episode counts are exact.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"
BTC = [sys.executable, "-m", "btc"]


def header(text: str) -> dict[str, str]:
    """The figures of a learned file's header comment block."""
    out: dict[str, str] = {}
    for line in text.splitlines():
        if not line.startswith("# "):
            break
        key, _, value = line[2:].partition(": ")
        out.setdefault(key, value)
        if key == "stuck":
            out["stuck"] = out.get("stuck", "") if out["stuck"] != value else value
    return out


def learn(levels: list[str], out: Path, budget: str, workers: int, seed: int, extra=()) -> dict:
    start = time.perf_counter()
    proc = subprocess.run(
        [*BTC, "learn", *levels, "-o", str(out), "--budget", budget, "--workers", str(workers),
         "--seed", str(seed), "-q", "--no-timing", *extra],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    wall = time.perf_counter() - start
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"btc learn failed ({proc.returncode}): {proc.stderr[-2000:]}")
    text = out.read_text(encoding="utf-8")
    h = header(text)
    episodes = re.match(r"(\d+) \(cache hits (\d+), ticks simulated (\d+)\)", h["episodes"])
    size = re.search(r"(\d+) after", h["tree size"])
    stuck = [line[len("# stuck: ") :] for line in text.splitlines() if line.startswith("# stuck: ")]
    return {
        "wall": wall,
        "episodes": int(episodes.group(1)),
        "ticks": int(episodes.group(3)),
        "size": int(size.group(1)),
        "stuck": stuck,
        "stopped": h.get("rules added", ""),
    }


def play(tree: Path, level: str) -> dict:
    proc = subprocess.run(
        [*BTC, "run", str(tree), level, "--json"], capture_output=True, text=True, cwd=ROOT
    )
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"btc run failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout)


def play_many(tree: Path, levels: list[str]) -> list[dict]:
    """Play ``tree`` on many levels in one process (faster than one `btc run` each)."""
    code = (
        "import json, sys\n"
        "import btc\n"
        "from btc.stdlib.platformer import vocabulary, run_episode\n"
        "from btc.stdlib.platformer.levels import load_spec\n"
        "tree = btc.compile(open(sys.argv[1]).read(), vocabularies=[vocabulary])\n"
        "for spec in sys.argv[2:]:\n"
        "    r = run_episode(tree, load_spec(spec))\n"
        "    print(json.dumps({'level': spec, 'status': r.status, 'fitness': r.fitness}))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(tree), *levels], capture_output=True, text=True, cwd=ROOT
    )
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-2000:])
    return [json.loads(line) for line in proc.stdout.splitlines()]


# -- real levels ---------------------------------------------------------------------------------


def part_real(args) -> None:
    folder = Path(args.levels)
    if not folder.is_dir():
        print(f"skipped: no sample levels at {folder}", file=sys.stderr)
        return
    levels = sorted(str(p) for p in folder.glob("*/*.txt"))
    if args.only:
        levels = [lv for lv in levels if any(o in lv for o in args.only)]
    tmp = Path(tempfile.mkdtemp(prefix="btc-learn-real-"))

    def one(level: str) -> dict:
        name = f"{Path(level).parent.name}/{Path(level).stem}"
        out = tmp / (name.replace("/", "_") + ".bt")
        row = learn([level], out, args.budget, args.workers, args.seed)
        result = play(out, level)
        row.update(name=name, won=result["status"] == "win", fitness=result["fitness"],
                   distance=result["distance"])  # fmt: skip
        print(f"  {name}: {'won' if row['won'] else 'lost'} {row['fitness']:.3f} "
              f"{row['episodes']} ep {row['wall']:.0f}s", file=sys.stderr, flush=True)  # fmt: skip
        return row

    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, levels))
    print(f"\nPer real level, learned alone: budget {args.budget}, {args.jobs} levels at once, "
          f"{args.workers} worker(s) each, seed {args.seed}\n")  # fmt: skip
    print("| level | won | fitness | distance px | episodes | ticks simulated | wall s | nodes "
          "| stuck at |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        stuck = "; ".join(s.split(": ", 1)[1] for s in r["stuck"]) if not r["won"] else ""
        print(f"| {r['name']} | {'yes' if r['won'] else 'no'} | {r['fitness']:.3f} | "
              f"{r['distance']:.0f} | {r['episodes']} | {r['ticks']} | {r['wall']:.0f} | "
              f"{r['size']} | {stuck} |")  # fmt: skip
    won = sum(r["won"] for r in rows)
    wall = statistics.median(r["wall"] for r in rows)
    nodes = statistics.median(r["size"] for r in rows)
    print(f"\nwon {won} of {len(rows)}; median wall {wall:.0f} s; median nodes {nodes:.0f}")


# -- generalisation --------------------------------------------------------------------------


def part_general(args) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="btc-learn-general-"))
    print(f"\nGeneralisation: learn on {args.train} generated levels (seeds 100-...), validate "
          f"on 20 (500-519), play {args.unseen} unseen (1000-...); "
          f"budget {args.budget}\n")  # fmt: skip
    print("| kind | training won | validation won | unseen won | nodes | episodes | wall s |")
    print("|---|---|---|---|---|---|---|")
    for kind in args.kinds:
        gen = f"examples/generated/{kind}.yaml"
        out = tmp / f"{kind}.bt"
        extra = ["--validate", f"{gen}@500-519", "--curriculum", "2", "--guard"]
        row = learn(
            [f"{gen}@100-{99 + args.train}"], out, args.budget, args.workers, args.seed, extra
        )
        h = header(out.read_text(encoding="utf-8"))
        unseen = play_many(out, [f"{gen}@{s}" for s in range(1000, 1000 + args.unseen)])
        wins = sum(r["status"] == "win" for r in unseen)
        print(f"| {kind} | {h['training'].removeprefix('won ')} | "
              f"{h.get('validation', '-').split(' (')[0].removeprefix('won ')} | "
              f"{wins}/{len(unseen)} | {row['size']} | {row['episodes']} | {row['wall']:.0f} |",
              flush=True)  # fmt: skip


# -- learning from demonstrations ---------------------------------------------------------------


def record_demo(agent: str, level: str, out: Path) -> None:
    proc = subprocess.run(
        [*BTC, "play", level, "--agent", agent, "--record", str(out)],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"btc play failed ({proc.returncode}): {proc.stderr[-2000:]}")


def episodes_to(log: Path, fitness: float) -> int | None:
    """The episodes a run had spent when its best fitness first reached ``fitness``."""
    for line in log.read_text(encoding="utf-8").splitlines():
        event = json.loads(line)
        if event["best"] >= fitness - 1e-9:
            return int(event["episodes"])
    return None


def start_fitness(text: str) -> float | None:
    """The training fitness of the tree a --demo run refined: the best imitation size tried,
    or with --dagger the best round's."""
    rounds = re.search(r"^# dagger: training fitness by round ([0-9., ]+) \(", text, re.M)
    if rounds:
        return max(float(x) for x in rounds.group(1).split(", "))
    tried = re.findall(r"^# imitation tried: .*, fitness ([0-9.]+)$", text, re.M)
    return max(map(float, tried)) if tried else None


def part_demo(args) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="btc-learn-demo-"))
    print(f"\nLearning from demonstrations ({args.agent}) against learning from scratch: "
          f"{args.train} generated levels (seeds 100-...), {args.unseen} unseen (1000-...), "
          f"budget {args.budget}\n")  # fmt: skip
    print("| kind | demonstrator won | how | imitation accuracy | start fitness | training won "
          "| training fitness | unseen won | nodes | episodes | episodes to F |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    hows = ("demo", "dagger", "scratch") if args.dagger else ("demo", "scratch")
    for kind in args.kinds:
        gen = f"examples/generated/{kind}.yaml"
        seeds = range(100, 100 + args.train)
        demos = []
        for s in seeds:
            path = tmp / f"{kind}-{s}.jsonl"
            record_demo(args.agent, f"{gen}@{s}", path)
            demos.append(path)
        shown = sum(
            json.loads(p.read_text().splitlines()[-1])["result"]["status"] == "win" for p in demos
        )
        runs = {}
        for how in hows:
            out, log = tmp / f"{kind}-{how}.bt", tmp / f"{kind}-{how}.jsonl"
            extra = ["--log", str(log)]
            if args.guard:
                extra += ["--validate", f"{gen}@500-519", "--guard"]
            levels = [f"{gen}@100-{99 + args.train}"]
            if how in ("demo", "dagger"):
                extra += ["--demo", *map(str, demos)]
            if how == "dagger":
                extra += ["--dagger", str(args.dagger)]
            row = learn(levels, out, args.budget, args.workers, args.seed, extra)
            text = out.read_text(encoding="utf-8")
            h = header(text)
            unseen = play_many(out, [f"{gen}@{s}" for s in range(1000, 1000 + args.unseen)])
            row.update(
                how=how, log=log, h=h, unseen=sum(r["status"] == "win" for r in unseen),
                fitness=max(json.loads(x)["best"] for x in log.read_text().splitlines()),
                accuracy=re.search(r"tree written presses exactly the demonstrated keys on "
                                   r"([0-9.]+%)", text),
                start=start_fitness(text),
            )  # fmt: skip
            runs[how] = row
        target = min(r["fitness"] for r in runs.values())
        for how, r in runs.items():
            acc = r["accuracy"].group(1) if r["accuracy"] else "-"
            start = "-" if r["start"] is None else f"{r['start']:.4f}"
            print(f"| {kind} | {shown}/{args.train} | {how} | {acc} | {start} | "
                  f"{r['h']['training'].removeprefix('won ')} | {r['fitness']:.4f} | "
                  f"{r['unseen']}/{args.unseen} | "
                  f"{r['size']} | {r['episodes']} | {episodes_to(r['log'], target)} |",
                  flush=True)  # fmt: skip


# -- what the receptive field allows -------------------------------------------------------------

FIELD_TREES = (
    "examples/mario.bt",
    "bench/trees/testbed3-field5.bt",
    "bench/trees/testbed3-field7.bt",
)


def part_field(args) -> None:
    """Hand-written trees on the testbed-3 family seen through a 5x5 and a 7x7 field: how much
    of the family a reactive tree over the field's conditions can win at all."""
    tmp = Path(tempfile.mkdtemp(prefix="btc-field-"))
    base = (ROOT / "examples/generated/testbed3.yaml").read_text(encoding="utf-8")
    assert "observation: {radius: 2}" in base
    print("\nHand-written trees on the testbed-3 family, by receptive field (seeds 100-199 and "
          "the unseen 1000-1099)\n")  # fmt: skip
    print("| tree | field | won @100-199 | won @1000-1099 |")
    print("|---|---|---|---|")
    for radius in (2, 3):
        family = tmp / f"testbed3-r{radius}.yaml"
        family.write_text(
            base.replace("observation: {radius: 2}", f"observation: {{radius: {radius}}}")
        )
        side = 2 * radius + 1
        for tree in FIELD_TREES:
            if tree.endswith("field7.bt") and radius < 3:
                continue  # reads a cell three tiles below Mario
            won = [
                sum(
                    r["status"] == "win"
                    for r in play_many(
                        ROOT / tree, [f"{family}@{s}" for s in range(lo, lo + args.unseen)]
                    )
                )  # fmt: skip
                for lo in (100, 1000)
            ]
            print(f"| {tree} | {side}x{side} | {won[0]}/{args.unseen} | {won[1]}/{args.unseen} |",
                  flush=True)  # fmt: skip


# -- greedy + GP vs pure GP ----------------------------------------------------------------------


def part_harder(args) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="btc-learn-harder-"))
    levels = list(args.harder)
    if args.harder_real and SHARED.is_dir():
        levels += [str(SHARED / name) for name in args.harder_real]
    print(f"\nGreedy + GP vs pure GP, same budget ({args.budget} episodes), learner seeds "
          f"1..{args.seeds}, {args.jobs} runs at once\n")  # fmt: skip
    print("| level | method | won | median episodes to win (lost: budget) | median fitness |")
    print("|---|---|---|---|---|")

    def one(job: tuple[str, str, int]) -> dict:
        level, method, seed = job
        out = tmp / f"{Path(level).parent.name}-{Path(level).stem}-{method}-{seed}.bt"
        row = learn([level], out, args.budget, args.workers, seed,
                    extra=["--method", method, "--no-antibloat"])  # fmt: skip
        result = play(out, level)
        row["won"] = result["status"] == "win"
        row["fitness"] = result["fitness"]
        return row

    jobs = [(lv, m, s) for lv in levels for m in ("greedy", "gp") for s in range(1, args.seeds + 1)]
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        rows = dict(zip(jobs, pool.map(one, jobs), strict=True))
    for level in levels:
        name = level if not level.startswith(str(SHARED)) else str(Path(level).relative_to(SHARED))
        for method in ("greedy", "gp"):
            runs = [rows[(level, method, s)] for s in range(1, args.seeds + 1)]
            won = sum(r["won"] for r in runs)
            eps = statistics.median(r["episodes"] if r["won"] else int(args.budget) for r in runs)
            fit = statistics.median(r["fitness"] for r in runs)
            print(f"| {name} | {method} | {won}/{len(runs)} | {eps:.0f} | {fit:.3f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "part", nargs="?", default="real", choices=("real", "general", "harder", "demo", "field")
    )
    parser.add_argument("--agent", default="astar", help="demo: who plays the demonstrations")
    parser.add_argument(
        "--guard",
        action="store_true",
        help="demo: both runs validate on seeds 500-519 with --guard",
    )
    parser.add_argument(
        "--dagger", type=int, default=0, help="demo: a third run with --dagger ROUNDS"
    )
    parser.add_argument("--budget", default=None)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--levels", default=str(SHARED))
    parser.add_argument("--only", nargs="*")
    parser.add_argument("--train", type=int, default=10)
    parser.add_argument("--unseen", type=int, default=100)
    parser.add_argument("--kinds", nargs="*", default=["testbed1", "testbed2", "testbed3"])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument(
        "--harder", nargs="*", default=["examples/testbed4.yaml", "examples/testbed5.yaml"]
    )
    parser.add_argument(
        "--harder-real",
        nargs="*",
        default=["ore/lvl-1.txt", "notch/lvl-902.txt"],
        help="harder: real sample levels too (paths under --levels' folder), when it exists",
    )
    parser.add_argument("--quick", action="store_true", help="a short look (make bench)")
    args = parser.parse_args()
    if args.quick:
        args.budget = args.budget or "20s"
        args.only = args.only or ["notch/lvl-902"]
        args.train, args.unseen, args.seeds = 2, 5, 1
    if args.part == "real":
        args.budget = args.budget or "10m"
        part_real(args)
    elif args.part == "general":
        args.budget = args.budget or "10m"
        part_general(args)
    elif args.part == "demo":
        args.budget = args.budget or "5m"
        part_demo(args)
    elif args.part == "field":
        part_field(args)
    else:
        args.budget = args.budget or "5000"
        part_harder(args)


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    main()
