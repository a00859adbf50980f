"""Before and after an engine change, side by side in one run: ``bench/engine_speed.py --quick``
(and, with ``--java``, ``bench/engine_vs_java.py --quick``) on a base build and on the installed
one, in alternating rounds, each side in both builds of the engine (pure Python and compiled).

The base is a folder on which ``import btc`` finds the build to compare with, e.g. the wheel of a
clean checkout of ``main``, unpacked (it holds the compiled engine and its sources):

    git worktree add /tmp/base main
    pip wheel --no-deps /tmp/base -w /tmp/wheel
    python -m zipfile -e /tmp/wheel/btc-*.whl /tmp/base-build
    python bench/engine_ab.py /tmp/base-build [--rounds 8] [--java] [--quick]

Both sides run this checkout's benchmark scripts, from a temporary folder (so no source tree
shadows either build), under ``nice -n 10``.  The machine is shared, so a round's figures move a
lot; the ratio reported is the median over rounds of after / before within one round (the two
ran back to back), beside the medians and the best of each side.  ``--count`` adds the pure
engine's bytecodes and Python calls per tick (``bench/engine_ops.py``), which the load does not
move.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

BENCH = Path(__file__).resolve().parent


def run(script: str, base: Path | None, pure: bool, cwd: str, *options: str) -> str:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env.pop("BTC_PURE_ENGINE", None)
    if base is not None:
        env["PYTHONPATH"] = str(base)
    if pure:
        env["BTC_PURE_ENGINE"] = "1"
    command = ["nice", "-n", "10", sys.executable, str(BENCH / script), *(options or ["--quick"])]
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=True)
    return done.stdout


def speed(out: str, build: str) -> float:
    found = re.search(r"engine: (\w+)", out)
    if found is None or found.group(1) != build:
        raise SystemExit(f"expected the {build} engine, the run says: {out[:200]!r}")
    median = re.search(r"min / median / max\s+[\d,]+ / ([\d,]+) / [\d,]+", out)
    assert median is not None, out
    return float(median.group(1).replace(",", ""))


def java_ratios(out: str) -> dict[str, float]:
    ratios = {}
    for key in ("step", "run", "trace"):
        found = re.search(rf"{key} ÷ java: median ([\d.]+)", out)
        if found is None:
            raise SystemExit(f"no '{key} ÷ java' figure (java or the framework missing?)")
        ratios[key] = float(found.group(1))
    return ratios


def report(name: str, before: list[float], after: list[float], digits: int = 0) -> None:
    paired = statistics.median(a / b for a, b in zip(after, before, strict=True))

    def figure(values: list[float]) -> str:
        return f"median {statistics.median(values):,.{digits}f} (best {max(values):,.{digits}f})"

    print(
        f"{name}: before {figure(before)}, after {figure(after)};"
        f" after / before, median of rounds: {paired:.3f}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "base", type=Path, nargs="?", help="folder holding the base build (btc/ inside)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="2 rounds; without BASE, skip (make bench)",
    )
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds (default 5)")
    parser.add_argument(
        "--build", choices=("both", "pure", "compiled"), default="both", help="engine builds timed"
    )
    parser.add_argument("--java", action="store_true", help="also bench/engine_vs_java.py")
    parser.add_argument(
        "--count", action="store_true", help="also bench/engine_ops.py (bytecodes, calls per tick)"
    )
    args = parser.parse_args(argv)
    if args.base is None:
        if args.quick:  # make bench runs every script: this one has nothing to compare with
            print("engine_ab.py: skipped: a before/after comparison needs a base build (BASE)")
            return 0
        parser.error("the base build is needed: python bench/engine_ab.py BASE (see --help)")
    if args.quick:
        args.rounds = 2
    if not (args.base / "btc" / "__init__.py").is_file():
        parser.error(f"{args.base} holds no btc package")
    builds = ("pure", "compiled") if args.build == "both" else (args.build,)
    ticks: dict[tuple[str, str], list[float]] = {}
    ratios: dict[tuple[str, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as cwd:
        for r in range(1, args.rounds + 1):
            for build in builds:
                for side, base in (("before", args.base), ("after", None)):
                    value = speed(run("engine_speed.py", base, build == "pure", cwd), build)
                    ticks.setdefault((build, side), []).append(value)
                    print(f"round {r}: {build:8s} {side:6s} {value:12,.0f} ticks/s", flush=True)
            if args.java:
                for side, base in (("before", args.base), ("after", None)):
                    found = java_ratios(run("engine_vs_java.py", base, False, cwd))
                    for key, value in found.items():
                        ratios.setdefault((key, side), []).append(value)
                    shown = ", ".join(f"{k} ÷ java {v:.2f}" for k, v in found.items())
                    print(f"round {r}: compiled {side:6s} {shown}", flush=True)
        if args.count:
            for side, base in (("before", args.base), ("after", None)):
                counted = run("engine_ops.py", base, True, cwd, "--ticks", "1000")
                print(f"pure engine, {side}: {counted.splitlines()[-1]}")
    for build in builds:
        report(
            f"engine_speed.py, {build}, median ticks/s",
            *(ticks[build, s] for s in ("before", "after")),
        )
    for key in ("step", "run", "trace") if args.java else ():
        report(
            f"engine_vs_java.py, {key} ÷ java", *(ratios[key, s] for s in ("before", "after")), 2
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
