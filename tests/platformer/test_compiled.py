"""The compiled engine (mypyc, setup.py) and its pure-Python sources play exactly alike.

setup.py compiles ``engine``, ``sprites`` and ``tiles`` when it can; ``BTC_PURE_ENGINE=1``
makes btc import their ``.py`` sources instead (``stdlib/platformer/__init__.py``).  These tests
run in whichever build this process has and replay the same games in a child process with the
other one: every per-tick state, the enemy cells and copies of a world taken mid-game must be
the same.  CI sets ``BTC_REQUIRE_COMPILED=1`` so that a build that silently fell back to pure
Python fails instead of testing one path twice.
"""

from __future__ import annotations

import copy
import hashlib
import os
import pickle
import random
import subprocess
import sys
from pathlib import Path

import pytest
from btc.stdlib.platformer import compiled_engine_available, engine_build
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED, World
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.generator import generate
from btc.stdlib.platformer.levels import Level
from btc.stdlib.platformer.vocabulary import PlatformerContext, observe, perceive

import btc

HERE = Path(__file__).resolve()
TRACE_LEVELS = HERE.parents[2].parent / "shared" / "platformer" / "traces" / "levels"


def _keys(seed: str, ticks: int) -> list[int]:
    """Running right with jumps of random length, SPEED released now and then (fireballs in
    fire mode), a few ticks of LEFT, DOWN or nothing."""
    rng = random.Random(seed)
    keys: list[int] = []
    while len(keys) < ticks:
        run = RIGHT | (SPEED if rng.random() < 0.8 else 0)
        keys += [run] * rng.randint(1, 10) + [run | JUMP] * rng.randint(1, 14)
        r = rng.random()
        if r < 0.1:
            keys += [LEFT | SPEED] * rng.randint(1, 8)
        elif r < 0.15:
            keys += [DOWN] * rng.randint(1, 4)
        elif r < 0.25:
            keys += [0] * rng.randint(1, 6)
    return keys[:ticks]


def _levels() -> list[tuple[str, list[str]]]:
    found = []
    for seed, difficulty, enemies in ((1, 2, "walking"), (2, 4, "mixed"), (3, 3, "flying")):
        rows = generate(seed=seed, length=120, difficulty=difficulty, enemies=enemies, gaps=True)
        found.append((f"generated-{seed}", rows))
    found.append(("enemies", ["-" * 40] * 11 + ["--M--g--k-r-y--G-K-R-Y--?--Q--S-T--*--F-"]
                  + ["-" * 40] * 2 + ["X" * 40] * 2))  # fmt: skip
    for path in sorted(TRACE_LEVELS.glob("*.txt")):
        found.append((path.stem, path.read_text().splitlines()))
    return found


def _seen(world: World, ctx: PlatformerContext) -> str:
    """The state, the enemy cells and what the conditions see (the learner's trace at radius
    2 and 3 and of the derived perception, cells beyond the radius-2 field)."""
    far = [ctx.enemy(dx, dy) for dx, dy in ((3, 0), (-3, 1), (4, -2))]
    derived = perceive(ctx, -1, True)
    return repr(
        (world.state(), sorted(world.enemy_cells()), observe(ctx), observe(ctx, 3), far, derived)
    )


def play_digest() -> str:
    """A digest of every state of a set of games, in this process's build."""
    total = hashlib.sha256()
    for name, rows in _levels():
        for mode in (0, 1, 2):
            world = World(rows, mode=mode, timer_ms=15000)
            keys = _keys(f"{name} {mode}", 500)
            states = [_seen(world, PlatformerContext(world))]
            copies = []
            for i, k in enumerate(keys):
                if world.status != "RUNNING":
                    break
                if i in (60, 200):
                    copies.append((i, copy.deepcopy(world), pickle.loads(pickle.dumps(world))))
                world.step(k)
                states.append(_seen(world, PlatformerContext(world)))
            for i, deep, pickled in copies:  # a copy plays on exactly as the original did
                for w in (deep, pickled):
                    replay = []
                    for k in keys[i:]:
                        if w.status != "RUNNING":
                            break
                        w.step(k)
                        replay.append(_seen(w, PlatformerContext(w)))
                    assert replay == states[i + 1 : i + 1 + len(replay)], (name, mode, i)
                    assert len(replay) == len(states) - 1 - i
            total.update("\n".join(states).encode())
    # whole episodes of examples/mario.bt, traced (the learner's path), plain, stalled, cut
    tree = btc.compile((HERE.parents[2] / "examples" / "mario.bt").read_text(encoding="utf-8"))
    for name, rows in _levels():
        for mode in (0, 2):
            level = Level(
                name, tuple(rows), mode=mode, time_limit=600, radius=2 + mode // 2, derived=mode > 0
            )
            for options in ({}, {"stall_ticks": 30}, {"max_ticks": 77}):
                result = run_episode(tree, level, trace=True, **options)
                t = result.trace
                seen = (result.to_json(), t.conditions, t.keys, t.xs, t.ys, t.fitness)
                assert run_episode(tree, level, **options) == result
                total.update(repr(seen).encode())
    return total.hexdigest()


def _other_build_env() -> dict[str, str]:
    env = dict(os.environ)
    if engine_build() == "compiled":
        env["BTC_PURE_ENGINE"] = "1"
    else:
        env.pop("BTC_PURE_ENGINE", None)
    return env


def _require_both() -> None:
    if not compiled_engine_available():
        pytest.skip("the engine is not compiled here (pip install . builds it with mypyc)")


def test_the_build_is_the_one_asked_for() -> None:
    if os.environ.get("BTC_PURE_ENGINE", "") not in ("", "0"):
        assert engine_build() == "pure"
    elif os.environ.get("BTC_REQUIRE_COMPILED", "") not in ("", "0"):
        assert engine_build() == "compiled", "BTC_REQUIRE_COMPILED is set: build with mypyc"
    assert engine_build() in ("pure", "compiled")


def test_copies_of_a_world_play_on_alike() -> None:
    play_digest()  # asserts inside


def test_compiled_and_pure_builds_play_identical_games() -> None:
    _require_both()
    here = play_digest()
    child = subprocess.run(
        [sys.executable, str(HERE)],
        env=_other_build_env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert child.returncode == 0, child.stderr
    build, digest = child.stdout.split()
    assert build != engine_build()
    assert digest == here


def test_the_reference_traces_pass_in_the_other_build() -> None:
    _require_both()
    child = subprocess.run(
        [sys.executable, "-m", "pytest", "-o", "addopts=", "-q", "-p", "no:cacheprovider",
         str(HERE.with_name("test_traces.py")), str(HERE.with_name("test_mechanics.py"))],
        env=_other_build_env(),
        capture_output=True,
        text=True,
        timeout=600,
        cwd=HERE.parent,  # not the checkout's root, whose btc/ would shadow the installed one
    )  # fmt: skip
    assert child.returncode == 0, child.stdout[-3000:] + child.stderr[-3000:]
    assert " passed" in child.stdout and " failed" not in child.stdout


if __name__ == "__main__":
    print(engine_build(), play_digest())


def test_python_subclasses_of_the_world_and_the_context_work() -> None:
    class Watched(World):
        def step(self, keys: int) -> None:
            super().step(keys)
            self.seen = self.tick  # a subclass instance may hold attributes of its own

    class Noting(PlatformerContext):
        pass

    world = Watched(["----", "M--F", "XXXX"], timer_ms=0)
    world.step(RIGHT)
    ctx = Noting(world)
    ctx.note = 1
    assert (world.seen, ctx.enemy(0, 0), ctx.note) == (1, False, 1)


def _fields(cls: type) -> list[str]:
    """Every instance attribute of a class: mypyc's list, or the __slots__ along the MRO."""
    compiled = getattr(cls, "__mypyc_attrs__", None)
    if compiled is not None:
        return [a for a in compiled if a != "__dict__"]
    return [a for k in cls.__mro__ for a in getattr(k, "__slots__", ())]


def test_a_copied_world_copies_every_field_of_every_sprite_and_of_the_world() -> None:
    from btc.stdlib.platformer import engine, sprites

    world = World(["----", "M--F", "XXXX"], timer_ms=0)
    kinds = [engine.Mario, sprites.Enemy, sprites.FlowerEnemy, sprites.Shell, sprites.Fireball]
    kinds += [sprites.BulletBill, sprites.Mushroom, sprites.LifeMushroom, sprites.FireFlower]
    for kind in kinds:
        original = kind()
        for name in _fields(kind):
            value = getattr(original, name, None)
            if isinstance(value, bool):
                setattr(original, name, not value)
            elif isinstance(value, int):
                setattr(original, name, value + 7)
            elif isinstance(value, float):
                setattr(original, name, value + 1.5)
            elif isinstance(value, str):
                setattr(original, name, value + "!")
        twin = original.clone(world)
        assert twin.world is world and type(twin) is kind
        for name in _fields(kind):
            if name != "world":
                assert getattr(twin, name) == getattr(original, name), (kind.__name__, name)
    if engine_build() == "pure":  # the pure World keeps its fields in __dict__
        assert set(vars(world)) == engine._WORLD_FIELDS
    else:
        assert set(_fields(World)) == engine._WORLD_FIELDS


def test_a_deep_copy_keeps_identities_and_extra_attributes() -> None:
    world = World(dict(_levels())["enemies"], mode=2, timer_ms=0)
    for _ in range(20):
        world.step(RIGHT)
    assert world.status == "RUNNING" and len(world.sprites) > 2
    copied, mario, second = copy.deepcopy((world, world.mario, world.sprites[1]))
    assert mario is copied.mario and second is copied.sprites[1]
    assert all(s.world is copied for s in copied.sprites)
    assert copied.level is not world.level and copied.level.tiles == world.level.tiles

    class Noted(World):
        pass

    noted = Noted(["----", "M--F", "XXXX"], timer_ms=0)
    noted.note = [1, 2]
    twin = copy.deepcopy(noted)
    assert type(twin) is Noted and twin.note == [1, 2] and twin.note is not noted.note
