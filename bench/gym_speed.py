"""What does the Gymnasium interface cost?  Steps per second through ``btc/Platformer-v0``, side
by side with ``run_episode`` playing the same tree on the same levels.

For each testbed it plays ``examples/mario.bt`` (about 20 nodes) four ways, all giving the same
episode (tests/platformer/test_gym.py checks that):

- **run_episode**: ``run_episode(tree, level)``, what ``btc run`` and the learner do;
- **env+world**: ``env.step(policy(env.world))``, the tree ticked on the world, the observation
  built and thrown away;
- **env+obs**: ``env.step(policy(observation))``, the tree reading the observation's grids;
- **env bare**: ``env.step`` with the actions of that episode replayed, no tree: the cost of
  the environment alone (engine step, observation, info).

Each is repeated in interleaved rounds for ``--seconds`` of CPU time; figures are game ticks
(env steps) per CPU second on one core, episodes from ``reset``, and the ratio to run_episode.

    python bench/gym_speed.py [--seconds S] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from btc.stdlib.platformer import engine_build
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.gym import PlatformerEnv, TreePolicy, keys_to_action
from btc.stdlib.platformer.levels import load_level
from btc.stdlib.platformer.vocabulary import vocabulary

import btc

ROOT = Path(__file__).resolve().parent.parent


def rate(play, seconds: float) -> float:
    """Ticks per CPU second of ``play()`` (one episode, returning its ticks) over ``seconds``."""
    ticks = 0
    clock = time.thread_time
    start = clock()
    while True:
        ticks += play()
        elapsed = clock() - start
        if elapsed >= seconds:
            return ticks / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="CPU seconds per figure")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best kept)")
    parser.add_argument("--quick", action="store_true", help="0.5 s per figure, 1 round")
    args = parser.parse_args()
    seconds, rounds = (0.5, 1) if args.quick else (args.seconds, args.rounds)

    source = (ROOT / "examples" / "mario.bt").read_text()
    tree = btc.compile(source, vocabularies=[vocabulary])
    print(f"engine: {engine_build()}; tree: examples/mario.bt; best of {rounds} x {seconds} s")
    print(
        f"{'level':<10} {'ticks':>6} {'run_episode':>12} {'env+world':>10} {'env+obs':>9} "
        f"{'env bare':>9}   ratios to run_episode"
    )
    for i in (1, 2, 3):
        path = ROOT / "examples" / f"testbed{i}.yaml"
        level = load_level(path)
        env = PlatformerEnv(level)
        policy = TreePolicy(tree)
        keys: list[int] = []

        def record(world, ctx, keys=keys) -> None:
            keys.append(ctx.keys)

        expected = run_episode(tree, level, on_tick=record)
        actions = [keys_to_action(k) for k in keys]

        def by_run_episode(level=level) -> int:
            return run_episode(tree, level).ticks

        def by_env(from_world: bool, env=env, policy=policy) -> int:
            observation, _ = env.reset()
            policy.reset()
            done = False
            while not done:
                action = policy(env.world if from_world else observation)
                observation, _, terminated, truncated, _ = env.step(action)
                done = terminated or truncated
            return env.world.tick

        def bare(env=env, actions=actions) -> int:
            env.reset()
            step = env.step
            for action in actions:
                step(action)
            return env.world.tick

        for play in (lambda: by_env(True), lambda: by_env(False), bare):
            assert play() == expected.ticks and env.result() == expected
        plays = {
            "run_episode": by_run_episode,
            "env+world": lambda: by_env(True),
            "env+obs": lambda: by_env(False),
            "env bare": bare,
        }
        best = dict.fromkeys(plays, 0.0)
        for _ in range(rounds):
            for name, play in plays.items():
                best[name] = max(best[name], rate(play, seconds))
        base = best["run_episode"]
        ratios = " / ".join(f"{best[n] / base:.3f}" for n in ("env+world", "env+obs", "env bare"))
        print(
            f"testbed{i:<3} {expected.ticks:>6} {base:>12,.0f} {best['env+world']:>10,.0f} "
            f"{best['env+obs']:>9,.0f} {best['env bare']:>9,.0f}   {ratios}"
        )


if __name__ == "__main__":
    main()
