"""btc's engine against the Mario AI Framework's own world update, side by side in one run.

For every level of the set, both engines play the same key script (one bitmask per tick): the
Java framework through a small headless driver (``bench/java/EngineDriver.java``: a world built
as the reference traces were, then ``MarioWorld.update`` only), btc through ``World.step``.
Both sides time only the update loop (world construction and tick 0 excluded), in the CPU time
of the thread that plays (so the figures are per core); the JVM runs with the serial collector
so its garbage collection is paid on that thread too, and its JIT is warmed on every level before
anything is timed.  Java and Python are timed in interleaved rounds, level by level, and each
side keeps its best round.  Before timing, Mario's x and y after every tick are compared: the
benchmark also guards the port's fidelity.

Two workloads per level:

- **script**: a key script of up to 1,500 ticks that plays the level well (fire mode, no time
  limit), kept in ``bench/engine_vs_java_scripts.txt``; ``--make-scripts`` plans the missing
  ones with :func:`plan_script`.  btc's figure is ``World.step``.
- **tree**: the keys that ``examples/mario.bt`` presses on the level as ``btc run`` plays it
  (the level's defaults: fire, 3,000 ticks).  btc's figures are ``run_episode(tree, level)``,
  what ``btc run`` and the learner's fitness do (the tree's cost and the world's construction
  included), and the same with ``trace=True`` (the learner's condition trace); Java's is the
  update alone on those keys.

Levels: the 16 sample levels in ``../shared/platformer/levels/mario-ai-framework/`` and four
more of the framework's own (``original/lvl-1..3``, ``patternCount/lvl-1``) read from a checkout
of the framework (``--framework``).  ``--quick``: six levels, fewer rounds.

The framework is not part of this repository and this script does not build it: point
``--classes`` (or ``BTC_MARIO_CLASSES``) at the framework's compiled classes (a folder or a jar
of amidos2006/Mario-AI-Framework at b0f01f22) and ``--framework`` (``BTC_MARIO_FRAMEWORK``) at a
checkout of it for the extra levels (by default both are looked for in
``~/.cache/btc/mario-java/<commit>/classes`` and ``.../framework``).  The driver, which is
ours, is compiled with ``javac`` into
``~/.cache/btc/engine-driver/``.  Without java, javac or the classes the script says so and exits
0 after timing btc alone.  The engine timed is the one installed: the mypyc-compiled build, or
the pure-Python sources with ``BTC_PURE_ENGINE=1`` (docs/engine.md).

    python bench/engine_vs_java.py [--quick] [--rounds R] [--ticks N] [--classes DIR]
        [--framework DIR] [--workload script|tree|both]
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import os
import random
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from btc.stdlib.platformer import engine_build
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED, World
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.levels import load_level
from btc.stdlib.platformer.script import format_script, parse_script
from btc.stdlib.platformer.tiles import split_level_text

import btc

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"
DRIVER = ROOT / "bench" / "java" / "EngineDriver.java"
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "btc" / "engine-driver"
COMMIT = "b0f01f224f868cdedf6a4b1f75ecc4c7a1f53545"
#: Where the framework's classes and a checkout are looked for when not given.
DEFAULT_CLASSES = Path.home() / ".cache" / "btc" / "mario-java" / COMMIT / "classes"
DEFAULT_FRAMEWORK = Path.home() / ".cache" / "btc" / "mario-java" / COMMIT / "framework"

#: The framework's own levels that ../shared does not hold, read from --framework.
EXTRA_LEVELS = ["original/lvl-1.txt", "original/lvl-2.txt", "original/lvl-3.txt",
                "patternCount/lvl-1.txt"]  # fmt: skip
QUICK_LEVELS = ["original/lvl-1.txt", "original/lvl-4.txt", "notch/lvl-900.txt",
                "hopper/lvl-1.txt", "ore/lvl-1.txt", "ge/lvl-1.txt"]  # fmt: skip
SCRIPT_TICKS = 1500
#: x/y may differ by this much (px) and still count as the same trajectory: the framework
#: keeps positions in float32, btc in float64 (the traces' tolerance is 0.01 px).
TOLERANCE = 0.01
#: The script workload's key scripts, one level a line: ``NAME SCRIPT`` (script.py's syntax).
SCRIPTS = ROOT / "bench" / "engine_vs_java_scripts.txt"
SCRIPTS_HEADER = (
    "# Key scripts of bench/engine_vs_java.py (fire mode, no time limit), one level a line.\n"
    "# Made by its plan_script (python bench/engine_vs_java.py --make-scripts).\n"
)


@dataclass
class Job:
    """One level and one key script, as both engines play it."""

    name: str
    path: Path
    rows: list[str]
    mode: int
    timer_ms: int
    keys: list[int]
    level: object = None  # levels.Level, for the tree workload
    played: int = 0  # ticks of one episode
    rates: dict[str, list[float]] = field(default_factory=dict)


def _chunk(rng: random.Random) -> list[int]:
    run = RIGHT | (SPEED if rng.random() < 0.8 else 0)
    keys = [run] * rng.randint(1, 10) + [run | JUMP] * rng.randint(1, 14)
    r = rng.random()
    if r < 0.1:
        keys += [LEFT | (SPEED if rng.random() < 0.5 else 0)] * rng.randint(1, 8)
    elif r < 0.15:
        keys += [DOWN] * rng.randint(1, 4)
    elif r < 0.25:
        keys += [0] * rng.randint(1, 6)
    return keys


def plan_script(name: str, rows: list[str], ticks: int = SCRIPT_TICKS) -> list[int]:
    """A key script that plays the level well, found by a seeded random search on btc's engine:
    chunks of running right with a jump held 1-14 ticks (sometimes without SPEED, which throws
    fireballs in fire mode when pressed again, a few ticks of LEFT, DOWN or nothing) are kept
    when Mario neither falls below the map nor (for the first tries) gets hit; after repeated
    failures the search backs up one chunk.  It ends on a win or after ``ticks`` ticks."""
    rng = random.Random(f"btc engine_vs_java {name}")
    world = World(rows, mode=2, timer_ms=0)
    bottom = world.level.height
    keys: list[int] = []
    saves = [(0, world, 0)]  # (keys kept, the world after them, tries from there)
    fails = 0
    while len(keys) < ticks and fails < 3000:
        chunk = _chunk(rng)
        base, start, tries = saves[-1]
        saves[-1] = (base, start, tries + 1)
        w = copy.deepcopy(start)
        for k in chunk:
            w.step(k)
            if w.status != "RUNNING" or w.mario.y > bottom:
                break
        if w.status == "LOSE" or w.mario.y > bottom or (w.hits > start.hits and tries < 10):
            fails += 1
            if tries > 12 and len(saves) > 1:
                saves.pop()
            continue
        keys = keys[:base] + chunk[: w.tick - start.tick]
        saves.append((len(keys), w, 0))
        if w.status == "WIN":
            break
    return keys[:ticks]


def load_scripts() -> dict[str, str]:
    if not SCRIPTS.exists():
        return {}
    found = {}
    for line in SCRIPTS.read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            name, script = line.split(" ", 1)
            found[name] = script
    return found


def save_scripts(scripts: dict[str, str]) -> None:
    text = "".join(f"{n} {s}\n" for n, s in sorted(scripts.items()))
    tmp = SCRIPTS.with_suffix(".tmp")
    tmp.write_text(SCRIPTS_HEADER + text, encoding="utf-8")
    tmp.replace(SCRIPTS)


def level_paths(framework: Path | None, quick: bool) -> list[tuple[str, Path]]:
    found = {str(p.relative_to(SHARED)): p for p in sorted(SHARED.glob("*/*.txt"))}
    if framework is not None:
        for rel in EXTRA_LEVELS:
            p = framework / "levels" / rel
            if p.exists() and rel not in found:
                found[rel] = p
    names = sorted(found, key=lambda n: (n.split("/")[0], int(n.split("-")[-1][:-4])))
    if quick:
        names = [n for n in QUICK_LEVELS if n in found]
    return [(n, found[n]) for n in names]


# -- btc's side ----------------------------------------------------------------------------------


def btc_trajectory(job: Job) -> tuple[str, list[tuple[float, float]]]:
    world = World(job.rows, mode=job.mode, timer_ms=job.timer_ms)
    xy = [(world.mario.x, world.mario.y)]
    for k in job.keys:
        if world.status != "RUNNING":
            break
        world.step(k)
        xy.append((world.mario.x, world.mario.y))
    return world.status, xy


def btc_step_rate(job: Job, want: int) -> float:
    """Ticks per CPU second of World.step on the job's script, whole episodes until ``want``."""
    played = 0
    cpu = 0.0
    clock = time.thread_time
    rows, mode, timer, keys = job.rows, job.mode, job.timer_ms, job.keys
    while played < want:
        world = World(rows, mode=mode, timer_ms=timer)
        step = world.step
        k = 0
        c0 = clock()
        for key in keys:
            if world.status != "RUNNING":
                break
            step(key)
            k += 1
        cpu += clock() - c0
        played += k
        if k == 0:
            break
    return played / cpu


def btc_episode_rate(job: Job, tree, want: int, trace: bool) -> float:
    played = 0
    cpu = 0.0
    clock = time.thread_time
    while played < want:
        c0 = clock()
        result = run_episode(tree, job.level, trace=trace)
        cpu += clock() - c0
        played += result.ticks
    return played / cpu


# -- the Java side -------------------------------------------------------------------------------


class Java:
    """The headless driver in a JVM of its own, fed one command a line."""

    def __init__(self, classes: Path) -> None:
        source = DRIVER.read_bytes()
        digest = hashlib.sha256(source + str(classes.resolve()).encode()).hexdigest()[:16]
        out = CACHE / digest
        if not (out / "EngineDriver.class").exists():
            CACHE.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix="tmp-", dir=CACHE))
            subprocess.run(
                ["javac", "-nowarn", "-cp", str(classes), "-d", str(tmp), str(DRIVER)],
                check=True,
            )
            if out.exists():
                shutil.rmtree(out)
            tmp.rename(out)
        cp = os.pathsep.join([str(out), str(classes)])
        self.proc = subprocess.Popen(
            ["java", "-Djava.awt.headless=true", "-XX:+UseSerialGC", "-Xss8m", "-cp", cp,
             "EngineDriver"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )  # fmt: skip

    def ask(self, line: str) -> list[str]:
        assert self.proc.stdin and self.proc.stdout
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline().split()
        if not answer or answer[0] == "error":
            raise RuntimeError(f"java driver: {line!r} -> {answer}")
        return answer

    def load(self, key: str, job: Job, script_dir: Path) -> None:
        script = script_dir / f"{key}.keys"
        script.write_text("".join(f"{k}\n" for k in job.keys))
        self.ask(f"level {key} {job.mode} {job.timer_ms} {job.path} {script}")

    def trajectory(self, key: str) -> tuple[str, list[tuple[float, float]]]:
        answer = self.ask(f"trace {key}")
        status, n = answer[2], int(answer[3])
        bits = [struct.unpack(">f", bytes.fromhex(h.rjust(8, "0")))[0] for h in answer[4:]]
        assert len(bits) == 2 * n
        return status, list(zip(bits[0::2], bits[1::2], strict=True))

    def rate(self, key: str, want: int) -> float:
        answer = self.ask(f"time {key} {want}")
        return int(answer[2]) / (int(answer[3]) * 1e-9)

    def close(self) -> None:
        try:
            self.ask("quit")
        except (RuntimeError, BrokenPipeError, OSError):
            pass
        self.proc.wait(timeout=10)


def compare(a: tuple[str, list], b: tuple[str, list]) -> str:
    """'same' or where the two trajectories part."""
    (sa, xa), (sb, xb) = a, b
    worst = 0.0
    for tick, ((x1, y1), (x2, y2)) in enumerate(zip(xa, xb, strict=False)):
        d = max(abs(x1 - x2), abs(y1 - y2))
        worst = max(worst, d)
        if d > TOLERANCE:
            return f"DIFFERS at tick {tick}: btc ({x1:.3f}, {y1:.3f}) java ({x2:.3f}, {y2:.3f})"
    if len(xa) != len(xb) or sa != sb:
        return f"DIFFERS: btc {sa} after {len(xa) - 1} ticks, java {sb} after {len(xb) - 1}"
    return f"same ({len(xa) - 1} ticks, {sa}, max |d| {worst:.1e} px)"


def java_setup(args) -> tuple[Java | None, str]:
    if shutil.which("java") is None or shutil.which("javac") is None:
        return None, "java or javac not found"
    classes = args.classes
    if classes is None or not classes.exists():
        return None, (
            "the framework's compiled classes were not found (give --classes or set "
            f"BTC_MARIO_CLASSES; looked in {classes})"
        )
    if not (classes / "engine" / "core" / "MarioWorld.class").exists() and classes.is_dir():
        return None, f"{classes} holds no engine/core/MarioWorld.class"
    return Java(classes), ""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    env_classes = os.environ.get("BTC_MARIO_CLASSES")
    env_framework = os.environ.get("BTC_MARIO_FRAMEWORK")
    parser.add_argument("--classes", type=Path,
                        default=Path(env_classes) if env_classes else DEFAULT_CLASSES,
                        help="the framework's compiled classes (folder or jar)")  # fmt: skip
    parser.add_argument("--framework", type=Path,
                        default=Path(env_framework) if env_framework else
                        DEFAULT_FRAMEWORK if DEFAULT_FRAMEWORK.is_dir() else None,
                        help="a checkout of the framework (for its levels/)")  # fmt: skip
    parser.add_argument("--rounds", type=int, default=5, help="interleaved timing rounds")
    parser.add_argument("--ticks", type=int, default=15_000, help="ticks per level, side, round")
    parser.add_argument("--workload", choices=("script", "tree", "both"), default="both")
    parser.add_argument("--quick", action="store_true", help="six levels, two short rounds")
    parser.add_argument("--make-scripts", action="store_true",
                        help=f"plan the missing levels' scripts into {SCRIPTS.name}")  # fmt: skip
    args = parser.parse_args(argv)
    if args.quick:
        args.rounds = min(args.rounds, 2)
        args.ticks = min(args.ticks, 6_000)

    print(f"btc engine: {engine_build()} (BTC_PURE_ENGINE=1 times the pure-Python sources)")
    paths = level_paths(args.framework, args.quick)
    if not paths:
        print(f"no levels found (looked in {SHARED})", file=sys.stderr)
        return 2
    if args.framework is None:
        print("note: no --framework checkout given; the framework's extra levels are left out")

    scripts = load_scripts()
    missing = [(n, p) for n, p in paths if n not in scripts]
    if missing and args.make_scripts:
        for name, path in missing:
            keys = plan_script(name, split_level_text(path.read_text(encoding="utf-8")))
            scripts[name] = format_script(keys)
            print(f"planned {name}: {len(keys)} ticks")
        save_scripts(scripts)
    elif missing:
        names = ", ".join(n for n, _ in missing)
        print(f"no script for {names} in {SCRIPTS.name}: left out of the script workload "
              "(--make-scripts plans them)")  # fmt: skip

    tree = btc.compile((ROOT / "examples" / "mario.bt").read_text(encoding="utf-8"))
    jobs: dict[str, Job] = {}
    for name, path in paths:
        rows = split_level_text(path.read_text(encoding="utf-8"))
        if args.workload in ("script", "both") and name in scripts:
            jobs[f"s{len(jobs)}"] = Job(name, path, rows, 2, 0, parse_script(scripts[name]))
        if args.workload in ("tree", "both"):
            level = load_level(path)
            result = run_episode(tree, level, trace=True)
            world = level.world()
            jobs[f"t{len(jobs)}"] = Job(
                name, path, list(level.rows), level.mode, world.time_left_ms + 30,
                list(result.trace.keys), level,
            )  # fmt: skip

    java, why = java_setup(args)
    if java is None:
        print(f"SKIP the Java side: {why}. Timing btc alone.")
    status = 0
    with tempfile.TemporaryDirectory(prefix="btc-vs-java-") as tmp:
        try:
            if java is not None:
                print("trajectories (Mario's x, y after every tick, btc vs Java):")
                for key, job in jobs.items():
                    java.load(key, job, Path(tmp))
                    mine = btc_trajectory(job)
                    job.played = len(mine[1]) - 1
                    verdict = compare(mine, java.trajectory(key))
                    if not verdict.startswith("same"):
                        status = 1
                    print(f"  {key[0]} {job.name:24s} {verdict}")
                # Warm the JIT on every level before anything is timed.
                warm = time.perf_counter()
                for _ in range(3):
                    for key in jobs:
                        java.rate(key, 3 * SCRIPT_TICKS)
                print(f"JIT warm-up: {time.perf_counter() - warm:.1f} s")
            for r in range(args.rounds):
                for key, job in jobs.items():
                    rates = job.rates
                    if java is not None:
                        rates.setdefault("java", []).append(java.rate(key, args.ticks))
                    if key[0] == "s":
                        rates.setdefault("step", []).append(btc_step_rate(job, args.ticks))
                    else:
                        want = args.ticks // 2
                        rates.setdefault("run", []).append(btc_episode_rate(job, tree, want, False))
                        rates.setdefault("trace", []).append(
                            btc_episode_rate(job, tree, want, True)
                        )
                print(f"round {r + 1}/{args.rounds} done", flush=True)
        finally:
            if java is not None:
                java.close()
    report(jobs, java is not None)
    return status


def report(jobs: dict[str, Job], with_java: bool) -> None:
    for kind, cols in (("s", ("step",)), ("t", ("run", "trace"))):
        chosen = [j for k, j in jobs.items() if k[0] == kind]
        if not chosen:
            continue
        title = (
            "script workload: World.step"
            if kind == "s"
            else ("tree workload: run_episode(examples/mario.bt), plain and traced")
        )
        print(f"\n{title} (ticks per CPU second, best of the rounds)")
        head = f"{'level':24s} {'ticks':>5s}"
        if with_java:
            head += f" {'java':>9s}"
        for c in cols:
            head += f" {c:>9s}" + (f" {'÷java':>6s}" if with_java else "")
        print(head)
        ratios: dict[str, list[float]] = {c: [] for c in cols}
        best: dict[str, list[float]] = {c: [] for c in ("java", *cols)}
        for job in chosen:
            ticks = job.played
            line = f"{job.name:24s} {ticks:5d}"
            top = {c: max(v) for c, v in job.rates.items()}
            for c, v in top.items():
                best[c].append(v)
            if with_java:
                line += f" {top['java']:9,.0f}"
            for c in cols:
                line += f" {top[c]:9,.0f}"
                if with_java:
                    ratio = top[c] / top["java"]
                    ratios[c].append(ratio)
                    line += f" {ratio:6.2f}"
            print(line)
        line = f"{'median':30s}"
        if with_java:
            line += f" {statistics.median(best['java']):9,.0f}"
        for c in cols:
            line += f" {statistics.median(best[c]):9,.0f}"
            if with_java:
                line += f" {statistics.median(ratios[c]):6.2f}"
        print(line)
        if with_java:
            for c in cols:
                print(f"  {c} ÷ java: median {statistics.median(ratios[c]):.2f}, "
                      f"min {min(ratios[c]):.2f}, max {max(ratios[c]):.2f}")  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
