"""Where a learning run's time goes (issue 22): engine, tree ticking, candidate building and
compiling, the learner's bookkeeping, inter-process traffic.

    python bench/learn_profile.py [--quick] [--workers 1 2] [--budget 1500] [--top 12]

Per run (``btc learn LEVEL --budget N --seed S``, an episode budget, so the work is fixed): the
run once without instrumentation (wall and CPU seconds of the whole process tree, the episodes
and ticks of its header), then once under ``cProfile``, whose time per function (``tottime``)
is summed into groups:

* **engine**: the game (``btc.stdlib.platformer`` engine, sprites, tiles, the context's
  sensors and ``play_episode``; compiled by mypyc these show as built-in calls);
* **tree ticking**: the generated tree code (``<btc ...>``), the task's composed ticks, the
  reference interpreter, the tracing and recording callbacks (usage worked out from masks);
* **build/compile**: checking, code generation and CPython's ``compile`` of candidates;
* **bookkeeping**: the learner (``stdlib/learner``), ``btc.ast``, ``btc.gp``, the task adapter;
* **traffic**: multiprocessing, pickling, waiting on workers (the parent's side; with
  ``--workers 2`` the workers' own time is not in the profile, and the wall figures say how
  well the two are used);
* **other**: start-up, imports, the rest.

cProfile inflates the Python-side costs (every Python call pays for the profiler, a mypyc call
pays once), so the shares are indicative; the uninstrumented line is the real total.  Run it on
the installed, compiled build, from outside the checkout (the script starts ``btc`` with this
interpreter from a temporary folder, so the source tree does not shadow the build).
"""

from __future__ import annotations

import argparse
import os
import pstats
import re
import resource
import subprocess
import sys
import tempfile
import time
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

GROUPS = ("engine", "tree ticking", "build/compile", "bookkeeping", "traffic", "other")

#: (group, pattern on "filename:function") in the order tried; the first match wins.
RULES = [
    (
        "tree ticking",
        r"^<btc |/btc/interpreter\.py|/btc/trace\.py|task\.py:(on_tick|tick|_statuses)$"
        r"|vocabulary\.py:(obstacle|enemy|can_jump|can_shoot|press)",
    ),
    (
        "engine",
        r"btc\.stdlib\.platformer|PlatformerContext|/platformer/(engine|sprites|tiles|context"
        r"|episode|snapshot)\.py|'(World|Mario|Sprite|Level)\w*' objects",
    ),
    (
        "build/compile",
        r"/btc/(compiler|checker|names|program|parser|recursion|blackboard)\.py|"
        r"built-in method builtins\.(compile|exec)|linecache",
    ),
    ("bookkeeping", r"/learner/|/btc/(ast|gp)\.py|/platformer/task\.py|/platformer/vocabulary"),
    (
        "traffic",
        r"multiprocessing|pickle|_pickle|select|poll|socket|selectors|threading|queue|"
        r"connection|distributed|'acquire' of|method 'recv|method 'send",
    ),
]


def group_of(filename: str, function: str) -> str:
    text = f"{filename}:{function}"
    for group, pattern in RULES:
        if re.search(pattern, text):
            return group
    return "other"


def levels(quick: bool) -> list[tuple[str, list[str]]]:
    """(label, level paths) of the runs: two testbeds and, when present, real sample levels."""
    runs = [
        ("testbed2", [str(ROOT / "examples" / "testbed2.yaml")]),
        ("testbed3", [str(ROOT / "examples" / "testbed3.yaml")]),
    ]
    real = [SHARED / "notch" / "lvl-900.txt", SHARED / "ore" / "lvl-1.txt"]
    runs += [(f"{p.parent.name}/{p.name}", [str(p)]) for p in real if p.is_file()]
    return [runs[1], runs[2]] if quick and len(runs) > 2 else runs


def learn_command(paths: list[str], out: Path, budget: int, workers: int, seed: int) -> list[str]:
    return [
        *paths,
        "-o",
        str(out),
        "--budget",
        str(budget),
        "--workers",
        str(workers),
        "--seed",
        str(seed),
        "--no-timing",
        "-q",
    ]


def header_counts(text: str) -> tuple[int, int]:
    found = re.search(r"# episodes: (\d+) \(cache hits \d+, ticks simulated (\d+)\)", text)
    assert found is not None, text[:400]
    return int(found.group(1)), int(found.group(2))


def timed(command: list[str], cwd: str) -> tuple[float, float]:
    """(wall, CPU seconds of the process and its children) of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):
        raise SystemExit(f"btc learn failed ({done.returncode}): {done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def profile_split(stats_file: Path, top: int) -> tuple[dict[str, float], list[str]]:
    stats = pstats.Stats(str(stats_file))
    totals = dict.fromkeys(GROUPS, 0.0)
    rows = []
    for (filename, line, function), (_, calls, tottime, _, _) in stats.stats.items():  # type: ignore[attr-defined]
        group = group_of(filename, function)
        totals[group] += tottime
        rows.append((tottime, calls, group, f"{Path(filename).name}:{line}({function})"))
    rows.sort(reverse=True)
    lines = [f"    {t:7.2f} s {c:>9,} calls  {g:13s} {name}" for t, c, g, name in rows[:top]]
    return totals, lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two runs, a small budget")
    parser.add_argument("--budget", type=int, default=None, help="episodes (default 1500)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1], help="default: 1")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--top", type=int, default=8, help="costliest functions shown per run")
    args = parser.parse_args(argv)
    budget = args.budget or (300 if args.quick else 1500)
    import btc.stdlib.platformer.engine as engine

    build = "compiled" if engine.__file__.endswith((".so", ".pyd")) else "pure Python"
    print(f"btc from {Path(btc_file()).parent}; engine: {build}")
    with tempfile.TemporaryDirectory() as cwd:
        for label, paths in levels(args.quick):
            for workers in args.workers:
                out = Path(cwd) / "out.bt"
                command = learn_command(paths, out, budget, workers, args.seed)
                wall, cpu = timed([sys.executable, "-m", "btc", "learn", *command], cwd)
                episodes, ticks = header_counts(out.read_text(encoding="utf-8"))
                print(
                    f"{label} --workers {workers} --budget {budget}: {episodes} episodes,"
                    f" {ticks:,} ticks; uninstrumented wall {wall:.1f} s, CPU {cpu:.1f} s:"
                    f" {ticks / cpu:,.0f} ticks/CPU-s, {episodes / cpu:,.1f} episodes/CPU-s,"
                    f" {episodes / wall:,.1f} episodes/wall-s"
                )
                prof = Path(cwd) / "run.prof"
                profiled = [sys.executable, "-m", "cProfile", "-o", str(prof), "-m", "btc"]
                timed([*profiled, "learn", *command], cwd)
                totals, rows = profile_split(prof, args.top)
                whole = sum(totals.values()) or 1.0
                split = ", ".join(f"{g} {100 * totals[g] / whole:.0f}%" for g in GROUPS)
                print(f"  profiled ({whole:.1f} s in the parent): {split}")
                for row in rows:
                    print(row)
    return 0


def btc_file() -> str:
    import btc

    return btc.__file__ or ""


if __name__ == "__main__":
    os.environ.pop("PYTHONPATH", None)
    sys.exit(main())
