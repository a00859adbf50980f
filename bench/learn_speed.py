"""The learner's speed before and after, side by side in one run (issue 22): the same seeded
``btc learn`` runs, with episode budgets so that both revisions do the same work, on a base
build and on the installed one.

    python bench/learn_speed.py --base /work/venv-base [--rounds 2] [--quick] [--workers]

``--base`` is the build to compare with: a virtualenv (its ``bin/python`` runs), a Python
executable, or a folder on which ``import btc`` finds the base build (put on ``PYTHONPATH``, as
``bench/engine_ab.py`` does).  Without it only this build is measured.

Per run and side, from the learner itself (``Learner.run`` timed in the process, so start-up
and imports are left out): ticks simulated per CPU-second, episodes per CPU-second, the share of
that CPU spent inside ``run_episode`` (the compiled episode loop: the engine and the tree's
ticks; ``bench/learn_profile.py`` splits the two), and whether the two sides wrote
byte-identical trees (same command, ``--no-timing``; header lines only the newer revision
writes, :data:`NEW_HEADER_LINES`, left out).  For this build, also ``run_episode`` of
the tree it learned, traced, on the run's first level (the issue's yardstick: learning should
simulate at least half as many ticks per CPU-second).  ``--workers``: episodes per
wall-second of ``--workers 1``, ``--workers 2`` and (with ``distributed`` installed)
``--cluster local:2``, this build only.

Both sides run from a temporary folder under ``nice -n 10`` (so no source tree shadows either
build), in alternating order; the machine is shared, so the ratio reported is the median over
rounds of after / before within a round.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The Mario AI Framework's sample levels: ``shared/`` beside the checkout or above it.
SHARED = next(
    (
        up / "shared" / "platformer" / "levels" / "mario-ai-framework"
        for up in ROOT.parents
        if (up / "shared" / "platformer" / "levels" / "mario-ai-framework").is_dir()
    ),
    ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework",
)

#: Run in the measured interpreter: ``btc learn`` with ``Learner.run`` and ``run_episode``
#: timed; prints one JSON line (after ``@@``).
DRIVER = r"""
import json, sys, time
import btc.stdlib.platformer.task as task_module
from btc.stdlib.learner import learner as learner_module

spent = [0.0]
inner = task_module.run_episode

def timed(*args, **kwargs):
    start = time.process_time()
    try:
        return inner(*args, **kwargs)
    finally:
        spent[0] += time.process_time() - start

task_module.run_episode = timed
out = {}
plain_run = learner_module.Learner.run

def run(self):
    cpu, wall = time.process_time(), time.perf_counter()
    result = plain_run(self)
    out.update(
        cpu=time.process_time() - cpu,
        wall=time.perf_counter() - wall,
        episodes=self.evaluator.episodes,
        ticks=self.evaluator.ticks,
        episode_cpu=spent[0],
    )
    return result

learner_module.Learner.run = run
from btc.cli import main

out["exit"] = main(sys.argv[2:])
if sys.argv[1].startswith("rate:"):  # run_episode of the learned tree, traced, on a level
    import btc
    from btc.stdlib.platformer import vocabulary
    from btc.stdlib.platformer.levels import load_spec

    tree = btc.compile(open("out.bt").read(), vocabularies=[vocabulary])
    level = load_spec(sys.argv[1][len("rate:"):])
    task_module.run_episode = inner
    best = 0.0
    for _ in range(3):
        start, ticks = time.process_time(), 0
        while time.process_time() - start < 0.4:
            ticks += inner(tree, level, trace=True).ticks
        best = max(best, ticks / (time.process_time() - start))
    out["traced_rate"] = best
print("@@" + json.dumps(out))
"""


def runs(quick: bool) -> list[tuple[str, list[str], int, int]]:
    """(label, levels, seed, episode budget) of the benchmark's learning runs."""
    examples = ROOT / "examples"
    out = [
        ("testbed2 seed 1", [str(examples / "testbed2.yaml")], 1, 2000),
        ("testbed3 seed 2", [str(examples / "testbed3.yaml")], 2, 2000),
        (
            "testbed2+3 seed 3",
            [str(examples / "testbed2.yaml"), str(examples / "testbed3.yaml")],
            3,
            1500,
        ),
    ]
    real = [("notch/lvl-900.txt", 1, 1500), ("ore/lvl-1.txt", 2, 1000)]
    for name, seed, budget in real:
        if (SHARED / name).is_file():
            out.append((f"{name} seed {seed}", [str(SHARED / name)], seed, budget))
    if quick:
        return [(label, levels, seed, budget // 3) for label, levels, seed, budget in out[1::2]]
    return out


def interpreter(base: Path | None) -> tuple[str, dict[str, str]]:
    """The Python to run and its environment, for the base (or this build, ``None``)."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env.pop("BTC_PURE_ENGINE", None)
    if base is None:
        return sys.executable, env
    if base.is_file():
        return str(base), env
    if (base / "bin" / "python").is_file():
        return str(base / "bin" / "python"), env
    if (base / "btc" / "__init__.py").is_file():
        env["PYTHONPATH"] = str(base)
        return sys.executable, env
    raise SystemExit(f"{base}: neither a Python, a virtualenv nor a folder holding btc/")


def learn(
    base: Path | None, levels: list[str], seed: int, budget: int, cwd: Path, *options: str
) -> tuple[dict, bytes]:
    python, env = interpreter(base)
    # "rate:LEVEL": this build also times run_episode of the tree it learned on LEVEL.
    mode = f"rate:{levels[0]}" if base is None and not options else "plain"
    command = ["nice", "-n", "10", python, "-c", DRIVER, mode, "learn", *levels, "-o", "out.bt"]
    command += ["--seed", str(seed), "--budget", str(budget), "--no-timing", "-q"]
    command += list(options) or ["--workers", "1"]
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    lines = [line for line in done.stdout.splitlines() if line.startswith("@@")]
    if not lines:
        raise SystemExit(f"btc learn failed ({done.returncode}): {done.stderr[-2000:]}")
    return json.loads(lines[-1][2:]), _without_new_header_lines((cwd / "out.bt").read_bytes())


#: Header lines a later revision writes and an earlier one did not: left out of the comparison
#: (the rest of the file, the tree and every figure, must be byte for byte the same).
NEW_HEADER_LINES = (b"# perception: ",)


def _without_new_header_lines(text: bytes) -> bytes:
    return b"".join(
        line for line in text.splitlines(keepends=True) if not line.startswith(NEW_HEADER_LINES)
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, help="the base build (virtualenv, python, folder)")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds (default 2)")
    parser.add_argument("--quick", action="store_true", help="two runs, a third of the budget")
    parser.add_argument(
        "--workers", action="store_true", help="also --workers 1 / 2 / --cluster local:2"
    )
    args = parser.parse_args(argv)
    rounds = 1 if args.quick else args.rounds
    sides: list[tuple[str, Path | None]] = [("after", None)]
    if args.base is not None:
        sides.insert(0, ("before", args.base))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for label, levels, seed, budget in runs(args.quick):
            figures: dict[str, list[dict]] = {side: [] for side, _ in sides}
            trees: dict[str, bytes] = {}
            for r in range(rounds):
                for side, base in sides if r % 2 == 0 else sides[::-1]:
                    cwd = folder / side
                    cwd.mkdir(exist_ok=True)
                    measured, tree = learn(base, levels, seed, budget, cwd)
                    figures[side].append(measured)
                    trees[side] = tree
            report(label, budget, figures, trees)
        if args.workers:
            scaling(folder)
    return 0


def report(label: str, budget: int, figures: dict[str, list[dict]], trees: dict) -> None:
    def line(side: str) -> str:
        runs_ = figures[side]
        ticks = statistics.median(f["ticks"] / f["cpu"] for f in runs_)
        episodes = statistics.median(f["episodes"] / f["cpu"] for f in runs_)
        share = statistics.median(f["episode_cpu"] / f["cpu"] for f in runs_)
        f = runs_[0]
        text = (
            f"{side} {ticks:8,.0f} ticks/CPU-s {episodes:6.1f} episodes/CPU-s,"
            f" {100 * share:3.0f}% in run_episode"
        )
        if "traced_rate" in f:
            rate = statistics.median(g["traced_rate"] for g in runs_)
            text += f"; run_episode traced {rate:,.0f} ticks/s (learning at {ticks / rate:.0%})"
        return text

    first = figures.get("after", [{}])[0]
    print(f"{label}, {first.get('episodes')} episodes, {first.get('ticks'):,} ticks:")
    for side in figures:
        print(f"  {line(side)}")
    if "before" in figures:
        paired = statistics.median(
            (a["episodes"] / a["cpu"]) / (b["episodes"] / b["cpu"])
            for a, b in zip(figures["after"], figures["before"], strict=True)
        )
        same = "yes" if trees["after"] == trees["before"] else "NO"
        print(f"  episodes/CPU-s after / before: {paired:.2f}x; trees byte-identical: {same}")


def scaling(folder: Path) -> None:
    """Episodes per wall-second of one run with 1 and 2 workers (and a local Dask cluster)."""
    candidates = runs(False)
    label, levels, seed, budget = next((r for r in candidates if "notch" in r[0]), candidates[-1])
    options = [("--workers 1", ["--workers", "1"]), ("--workers 2", ["--workers", "2"])]
    try:
        import distributed  # noqa: F401

        options.append(("--cluster local:2", ["--cluster", "local:2"]))
    except ImportError:
        print("(--cluster local:2 skipped: distributed is not installed)")
    rates, trees = {}, set()
    for name, option in options:
        cwd = folder / name.replace(" ", "").replace(":", "")
        cwd.mkdir(exist_ok=True)
        measured, tree = learn(None, levels, seed, budget, cwd, *option)
        trees.add(tree)
        rates[name] = measured["episodes"] / measured["wall"]
        print(f"{label} {name}: {rates[name]:,.1f} episodes/wall-s ({measured['wall']:.1f} s)")
    one = rates["--workers 1"]
    print(
        "  --workers 2 / --workers 1: "
        f"{rates['--workers 2'] / one:.2f}x"
        + (
            f"; --cluster local:2 / --workers 2: "
            f"{rates['--cluster local:2'] / rates['--workers 2']:.2f}x"
            if "--cluster local:2" in rates
            else ""
        )
        + f"; trees identical: {'yes' if len(trees) == 1 else 'NO'}"
    )


if __name__ == "__main__":
    sys.exit(main())
