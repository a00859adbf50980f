"""Evaluation throughput: the local process pool against a Dask cluster, side by side.

One batch is what the learner sends at a GP generation of a curriculum: ``--batch`` distinct
candidate trees, each on every level of ``--levels`` (``examples/generated/testbed1..3.yaml``
with seeds 1, 2, ...), the results back in submission order.  A
candidate is a random tree (``btc.gp.generate`` over the platformer vocabulary, at most 7 nodes)
tried before a T that runs right, ``fallback(candidate, sequence(right, shoot))``, the shape of
the learner's rule candidates; every repetition uses fresh trees (each worker compiles every
candidate, as in a run).  Backends, measured in turn on the same batches:

- **inline**: one process, no pool (the Evaluator with ``--workers 1``);
- **pool N**: the Evaluator's ``multiprocessing`` pool of N processes (``pool.map``, its chunk
  size);
- **dask N**: :class:`~btc.stdlib.learner.cluster.DaskBackend` on a ``LocalCluster`` of N
  single-threaded worker processes (one Player actor each, called directly; results as plain
  records, rebuilt and checked here).

Figures: episodes per second of wall time (the best of ``--reps``); the ratio of Dask to the
pool of as many workers, of the best batches and the median of the ratios batch by batch
(the two are measured one right after the other on the same trees, in turn first, so the
median pairs batches that ran under about the same load of the machine: **the paired ratio
is the figure the target of issue 15 is judged on**, "Dask overhead ≤ 10 % of the pool's
throughput at 2 workers", i.e. dask 2's paired ratio ≥ 0.90; its quartiles show the spread);
the machine's load average at the start and the end of the run; the CPU time per episode
of the client's process (all its threads: the pool's, the Dask client's, the LocalClusters'
schedulers and nannies, which live there) and of the backend's worker processes, over its
batches (``psutil``; less sensitive to the load than wall time); and the **per-batch
overhead**: the wall time of a batch of 2N empty-tree episodes on one tiny level (the work is
about 0.1 ms), i.e. what a batch costs beyond its episodes; and what one more chunk (a call to
a worker) adds to a batch (100 one-episode chunks against 4).  Start-up (pool, cluster) is left out.

    python bench/cluster_scaling.py [--batch 50] [--levels 60] [--reps 3] [--quick]

``--quick``: 20 candidates x 12 levels (240 episodes a batch), 40 batches (about 20 s).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import random
import statistics
import tempfile
import time
from pathlib import Path

import psutil
from btc.stdlib.learner.cluster import Cluster
from btc.stdlib.learner.fitness import _worker_init, _worker_run
from btc.stdlib.platformer import vocabulary
from btc.stdlib.platformer.task import PlatformerTask

from btc import gp
from btc.ast import Fallback, Leaf, Sequence

ROOT = Path(__file__).resolve().parent.parent


def level_set(n: int) -> list[str]:
    """A curriculum-like level set: the generator settings of testbeds 1-3, seeds 1, 2, ..."""
    return [
        str(ROOT / "examples" / "generated" / f"testbed{1 + i % 3}.yaml") + f"@{1 + i // 3}"
        for i in range(n)
    ]


TINY = """\
name: tiny
generate: {seed: 1, length: 40, difficulty: 1, enemies: none, gaps: false}
time_limit: 100
"""


def candidates(rng: random.Random, n: int) -> list:
    prims = gp.primitives(vocabulary)
    base = Sequence([Leaf("right"), Leaf("shoot")])
    seen: set = set()
    out = []
    while len(out) < n:
        tree = Fallback([gp.generate(prims, rng, max_depth=3, max_size=7), base])
        if tree not in seen:
            seen.add(tree)
            out.append(tree)
    return out


class Pool:
    def __init__(self, task: PlatformerTask, workers: int) -> None:
        ctx = multiprocessing.get_context(
            "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
        )
        self.workers = workers
        self.pool = ctx.Pool(workers, initializer=_worker_init, initargs=(task,))

    def pids(self) -> list[int]:
        return [p.pid for p in self.pool._pool]

    def map(self, kind: str, jobs: list) -> list:
        chunk = max(1, len(jobs) // (4 * self.workers))  # as Evaluator._simulate
        return self.pool.map(_worker_run, jobs, chunksize=chunk)

    def close(self) -> None:
        self.pool.terminate()
        self.pool.join()


class Inline:
    def __init__(self, task: PlatformerTask) -> None:
        self.task = task

    def map(self, kind: str, jobs: list) -> list:
        return [self.task.run(node, level) for node, level, _ in jobs]

    def pids(self) -> list[int]:
        return []

    def close(self) -> None:
        pass


def cpu_seconds(process: psutil.Process) -> float:
    times = process.cpu_times()
    return times.user + times.system


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--batch", type=int, default=50, help="candidates per batch")
    parser.add_argument("--levels", type=int, default=60, help="levels in the set")
    parser.add_argument("--reps", type=int, default=3, help="batches per backend (best kept)")
    parser.add_argument("--quick", action="store_true", help="a short run (make bench)")
    args = parser.parse_args()
    if args.quick:
        # 40 pairs: the median of the paired ratios moved by ±0.1 between runs with 20.
        args.batch, args.levels, args.reps = 20, 12, 40
    load = os.getloadavg()
    levels = level_set(args.levels)
    task = PlatformerTask(levels)
    _ = task.levels
    with tempfile.TemporaryDirectory() as tmp:
        tiny_path = Path(tmp) / "tiny.yaml"
        tiny_path.write_text(TINY)
        tiny = PlatformerTask([str(tiny_path)])
        _ = tiny.levels
        rng = random.Random(1)
        batches = [candidates(rng, args.batch) for _ in range(args.reps + 1)]  # +1: warm-up
        started = time.perf_counter()
        clusters = {n: Cluster(f"local:{n}") for n in (1, 2)}
        print(f"two LocalClusters started in {time.perf_counter() - started:.1f} s")
        backends = {
            "inline": (Inline(task), Inline(tiny), 1),
            "pool 1": (Pool(task, 1), Pool(tiny, 1), 1),
            "pool 2": (Pool(task, 2), Pool(tiny, 2), 2),
            "dask 1": (clusters[1].backend(task), clusters[1].backend(tiny), 1),
            "dask 2": (clusters[2].backend(task), clusters[2].backend(tiny), 2),
        }
        rates: dict[str, list[float]] = {name: [] for name in backends}
        # CPU seconds of the client's process and of the backend's workers over its batches.
        client = psutil.Process()
        workers_of = {
            name: [
                psutil.Process(pid)
                for pid in (
                    clusters[int(name[-1])].client.run(os.getpid).values()
                    if name.startswith("dask")
                    else backends[name][0].pids()
                )
            ]
            for name in backends
        }
        cpu: dict[str, list[float]] = {name: [0.0, 0.0] for name in backends}
        overheads: dict[str, list[float]] = {name: [] for name in backends}
        reference = None
        try:
            # Each Dask backend right beside its pool, which goes first on every other batch:
            # the load of the shared machine drifts, and a pair sees about the same.
            order = ["inline", "pool 1", "dask 1", "pool 2", "dask 2"]
            for rep, trees in enumerate(batches):
                jobs = [(t, level, None) for t in trees for level in range(len(levels))]
                turn = order if rep % 2 else [order[0], *order[:0:-1]]
                for name in turn:
                    backend, small, workers = backends[name]
                    before = cpu_seconds(client), sum(map(cpu_seconds, workers_of[name]))
                    start = time.perf_counter()
                    results = backend.map("run", jobs)
                    seconds = time.perf_counter() - start
                    after = cpu_seconds(client), sum(map(cpu_seconds, workers_of[name]))
                    if rep > 0:
                        cpu[name][0] += after[0] - before[0]
                        cpu[name][1] += after[1] - before[1]
                    if name == "inline":
                        reference = results
                    elif results != reference:
                        raise SystemExit(f"{name} gave other results than inline")
                    empty = [(None, 0, None)] * (2 * workers)
                    start = time.perf_counter()
                    small.map("run", empty)
                    overhead = time.perf_counter() - start
                    if rep > 0:  # the first batch warms the workers up (imports, levels)
                        rates[name].append(len(jobs) / seconds)
                        overheads[name].append(overhead)
            # What a chunk costs: 100 one-episode chunks against 4 (dask 2).
            small = backends["dask 2"][1]
            per_task = []
            for _ in range(3):
                timed = []
                for tasks in (4, 100):
                    small.tasks_per_worker = tasks // 2
                    start = time.perf_counter()
                    small.map("run", [(None, 0, None)] * tasks)
                    timed.append(time.perf_counter() - start)
                per_task.append((timed[1] - timed[0]) / 96)
        finally:
            for backend, small, _ in backends.values():
                backend.close()
                small.close()
            for cluster in clusters.values():
                cluster.close()
    episodes = len(batches[0]) * len(levels)
    ticks = sum(o.ticks for o in reference) / len(reference)
    end = os.getloadavg()
    print(
        f"batch: {args.batch} candidates x {len(levels)} levels = {episodes} episodes "
        f"(mean {ticks:.0f} ticks); best of {args.reps}; load average (1, 5, 15 min) "
        f"{load[0]:.1f} {load[1]:.1f} {load[2]:.1f} at the start, "
        f"{end[0]:.1f} {end[1]:.1f} {end[2]:.1f} at the end ({os.cpu_count()} cores)"
    )
    header = f"{'backend':<8} {'episodes/s':>11} {'vs pool N':>10} {'paired':>7}"
    print(f"{header} {'batch overhead ms':>18} {'CPU us/episode: client + workers':>33}")
    played = args.reps * episodes
    per_episode = {name: [t / played * 1e6 for t in cpu[name]] for name in backends}
    for name in backends:
        best = max(rates[name])
        ratio = paired = ""
        if name.startswith("dask"):
            pool = rates["pool " + name.split()[-1]]
            ratio = f"{best / max(pool):.2f}"
            pairs = zip(rates[name], pool, strict=True)
            paired = f"{statistics.median(d / p for d, p in pairs):.2f}"
        over = statistics.median(overheads[name]) * 1000
        used = "{:.1f} + {:.1f}".format(*per_episode[name])
        print(f"{name:<8} {best:>11.0f} {ratio:>10} {paired:>7} {over:>18.1f} {used:>33}")
    print(f"dask 2: {statistics.median(per_task) * 1000:.2f} ms more per chunk (100 vs 4)")
    total = {name: sum(per_episode[name]) for name in backends}
    print(f"dask 2: {total['dask 2'] / total['pool 2']:.2f} of the CPU per episode of pool 2")
    ratios = [d / p for d, p in zip(rates["dask 2"], rates["pool 2"], strict=True)]
    low, _, high = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
    verdict = "met" if statistics.median(ratios) >= 0.9 else "NOT met"
    print(
        f"target (dask 2 paired >= 0.90 of pool 2): {verdict}, paired "
        f"{statistics.median(ratios):.2f} (quartiles {low:.2f}-{high:.2f}, {len(ratios)} pairs)"
    )


if __name__ == "__main__":
    main()
