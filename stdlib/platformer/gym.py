"""A Gymnasium environment for the platformer, and btc trees as its policies.

    import gymnasium
    import btc.stdlib.platformer.gym                      # registers "btc/Platformer-v0"

    env = gymnasium.make("btc/Platformer-v0", level="examples/testbed2.yaml")
    policy = TreePolicy("examples/mario.bt")
    observation, info = env.reset(seed=0)
    policy.reset()
    done = False
    while not done:
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        done = terminated or truncated
    info["fitness"]                                       # = the sum of the rewards

The decisions (docs/gym.md gives the whole layout):

- **Observation**: a ``Dict`` of the receptive field as two ``(2r+1) x (2r+1)`` grids
  (``enemy``, ``obstacle``: row 0 is dy = +r, the top, column 0 is dx = -r; Mario's feet cell at
  ``[r, r]``; the values of the vocabulary's conditions, MECHANICS.md section 9 "Seed BT paper"),
  ``flags`` = (can_jump, can_shoot, on_ground, invulnerable), ``mode`` (0 small, 1 large, 2 fire)
  and ``mario`` = (x, y, xa, ya, time_left): position in px and velocity in px/tick as the
  framework's ``getMarioFloatPos``/``getMarioFloatVelocity`` give them, ticks left on the clock.
- **Actions**: the paper's five buttons (left, right, crouch, shoot, jump = the keys LEFT, RIGHT,
  DOWN, SPEED, JUMP, the framework's ``boolean[5]`` order, MECHANICS.md section 9 "Actions") as
  ``MultiBinary(5)``, or with ``actions="discrete"`` as ``Discrete(32)`` whose action a presses
  the keys of the bitmask a (LEFT 1, RIGHT 2, DOWN 4, SPEED 8, JUMP 16).
- **Reward**: the per-step difference of the fitness gamma (episode.py), so an episode's return
  is its final fitness, the score ``btc run`` and the learner give.
- **Termination**: win, death and the game's clock running out (a rule of the game, and the
  ticks left are observed) terminate; ``stall_ticks`` (no progress) and gymnasium's
  ``max_episode_steps`` truncate.
- **Levels and seeds**: with a generator level (none given, a mapping of ``generate:`` options, a
  ``level.yaml`` with ``generate:``), ``reset(seed=s)`` plays the generator's level ``s`` (the
  level ``btc learn gen.yaml@s`` plays); ``reset()`` draws the next level seed from the env's
  ``np_random``.  The engine has no randomness, so a fixed map ignores the seed.
- **Forward model**: ``clone_state()``/``restore_state(state)``, the framework's
  ``MarioForwardModel.clone`` for planning agents.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

try:
    import gymnasium
    import numpy as np
    from gymnasium import spaces
except ImportError as error:  # the optional extra
    raise ImportError(
        "btc.stdlib.platformer.gym needs gymnasium and numpy, the optional extra 'gym': "
        "pip install 'btc[gym]'"
    ) from error

from btc.stdlib.platformer import generator
from btc.stdlib.platformer.context import observe
from btc.stdlib.platformer.engine import GAME_LOSE, GAME_RUNNING, GAME_WIN
from btc.stdlib.platformer.episode import _STATUS, EpisodeResult, _scorer, episode_result
from btc.stdlib.platformer.levels import MAX_RADIUS, MODE_NAMES, MODES, Level, load_spec
from btc.stdlib.platformer.snapshot import snapshot
from btc.stdlib.platformer.vocabulary import PlatformerContext

from btc.errors import BTError
from btc.status import SUCCESS, Status

__all__ = [
    "ENV_ID",
    "BUTTONS",
    "PlatformerEnv",
    "EnvState",
    "TreePolicy",
    "ObservationContext",
    "keys_to_action",
    "action_to_keys",
    "register",
]

#: The id ``gymnasium.make`` knows the environment by (after this module is imported).
ENV_ID = "btc/Platformer-v0"

#: The paper's five actions in action-array order; button i is the engine's key bit i (LEFT,
#: RIGHT, DOWN, SPEED, JUMP: the framework's ``MarioActions``, MECHANICS.md section 9).
BUTTONS = ("left", "right", "crouch", "shoot", "jump")

#: Entries of the ``flags`` observation, in order.
FLAGS = ("can_jump", "can_shoot", "on_ground", "invulnerable")
#: Entries of the ``mario`` observation, in order.
MARIO = ("x", "y", "xa", "ya", "time_left")

_ACTION_KINDS = ("multibinary", "discrete")
_GENERATOR_OPTIONS = ("seed", "length", "difficulty", "enemies", "gaps", "pipes", "blocks", "coins")


def keys_to_action(keys: int, kind: str = "multibinary") -> Any:
    """The action pressing the key bitmask ``keys``: an int8 array of 5 (``multibinary``) or the
    int itself (``discrete``)."""
    if kind == "discrete":
        return int(keys)
    return np.array([keys >> i & 1 for i in range(len(BUTTONS))], dtype=np.int8)


def action_to_keys(action: Any, kind: str = "multibinary") -> int:
    """The key bitmask an action presses (the inverse of :func:`keys_to_action`); a
    :class:`~btc.BTError` (key ``action``) for an action outside the action space."""
    if kind == "discrete":
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()  # a 0-d array, as some agents hand a Discrete action back
        if isinstance(action, bool | np.bool_) or not isinstance(action, int | np.integer):
            raise BTError(f"action {action!r} is not an integer of Discrete(32)", key="action")
        keys = int(action)
        if not 0 <= keys < 1 << len(BUTTONS):
            raise BTError(f"action {keys} is outside Discrete(32) (0 to 31)", key="action")
        return keys
    # One dict lookup for the 32 legal actions (bools and numpy integers hash as the ints).
    keys = None
    try:
        if isinstance(action, np.ndarray):
            if action.dtype.kind in "biu":
                keys = _KEYS.get(tuple(action.tolist()))
        elif isinstance(action, list | tuple):
            keys = _KEYS.get(tuple(action))
    except TypeError:  # unhashable entries: nested lists, a 2-d array
        keys = None
    if keys is None:
        raise BTError(
            f"action {action!r} is not a MultiBinary(5) array of 0/1 for {', '.join(BUTTONS)}",
            key="action",
        )
    return keys


#: MultiBinary(5) action (as a tuple of 0/1) -> the keys it presses.
_KEYS = {tuple(keys >> i & 1 for i in range(len(BUTTONS))): keys for keys in range(32)}


class _Levels:
    """Where the env's levels come from: one fixed level, or the generator's level of a seed."""

    #: Generated levels kept by seed (a training set of seeds is generated once).
    CACHE = 256

    def __init__(self, level: Any) -> None:
        self.fixed: Level | None = None
        self.template = Level(name="generated", rows=("-", "X"))  # settings of generated ones
        self.options: dict[str, Any] = {}  # generator options, without the seed
        self._cache: dict[int, Level] = {}
        if level is None:
            pass
        elif isinstance(level, Level):
            self.fixed = level
        elif isinstance(level, Mapping):
            self.options = _generator_options(level)
            if "seed" in self.options:  # one level of the generator, as gen.yaml@N
                self.fixed = self.level(self.options.pop("seed"))
        elif isinstance(level, str | os.PathLike):
            spec = os.fspath(level)
            self.fixed = load_spec(spec)  # validates the file (errors name it)
            options = _generate_options_of(spec)
            if options is not None:
                # As load_level(path, seed=s) makes it, without reading the yaml every reset.
                self.template, self.options, self.fixed = self.fixed, options, None
        else:
            raise BTError(
                f"level must be a path, a btc Level or a mapping of generator options, not "
                f"{type(level).__name__}",
                key="level",
            )

    @property
    def seeded(self) -> bool:
        return self.fixed is None

    def level(self, seed: int) -> Level:
        if self.fixed is not None:
            return self.fixed
        level = self._cache.get(seed)
        if level is None:
            rows = tuple(generator.generate(seed=seed, **self.options))
            level = self.template.replace(name=f"{self.template.name}@{seed}", rows=rows)
            if len(self._cache) >= self.CACHE:
                self._cache.pop(next(iter(self._cache)))  # the oldest
            self._cache[seed] = level
        return level


def _generator_options(level: Mapping[Any, Any]) -> dict[str, Any]:
    """Check a mapping of generator options as ``generate:`` in a level.yaml is checked."""
    options: dict[str, Any] = {}
    for key, value in level.items():
        path = f"level.{key}"
        if key not in _GENERATOR_OPTIONS:
            hint = difflib.get_close_matches(str(key), _GENERATOR_OPTIONS, n=1)
            suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise BTError(
                f"unknown generator option '{key}'{suggestion}; expected one of: "
                f"{', '.join(_GENERATOR_OPTIONS)}",
                key=path,
            )
        if key in ("gaps", "pipes", "blocks", "coins"):
            if not isinstance(value, bool):
                raise BTError(f"'{path}' must be true or false, not {value!r}", key=path)
        elif key == "enemies":
            if value not in generator.ENEMY_SETS:
                raise BTError(
                    f"'{path}' must be one of {', '.join(generator.ENEMY_SETS)}, not {value!r}",
                    key=path,
                )
        else:
            low, high = {
                "seed": (None, None),
                "length": (generator.MIN_LENGTH, generator.MAX_LENGTH),
                "difficulty": (0, generator.MAX_DIFFICULTY),
            }[key]
            _check_int(value, path, low, high)
        options[key] = value
    return options


def _check_int(value: Any, path: str, low: int | None, high: int | None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise BTError(f"'{path}' must be an integer, not {value!r}", key=path)
    if (low is not None and value < low) or (high is not None and value > high):
        bounds = f"at least {low}" if high is None else f"between {low} and {high}"
        raise BTError(f"'{path}' must be {bounds}, not {value}", key=path)
    return int(value)


def _generate_options_of(spec: str) -> dict[str, Any] | None:
    """The ``generate:`` options (without the seed) of a level.yaml named without ``@seed``;
    None for any other level file."""
    from btc.stdlib.platformer.levels import split_seed

    path, seed = split_seed(spec)
    if seed is not None or not path.lower().endswith((".yaml", ".yml")):
        return None
    import yaml

    from btc.files import read_text

    data = yaml.safe_load(read_text(path))  # load_spec has already validated the file
    if not isinstance(data, dict) or "generate" not in data:
        return None
    return {k: v for k, v in data["generate"].items() if k != "seed"}


class PlatformerEnv(gymnasium.Env):
    """The platformer as a Gymnasium environment (this module's docstring, docs/gym.md).

    ``level``: a path (a framework ``.txt`` map, a ``level.yaml``, ``gen.yaml@N``), a
    :class:`~btc.stdlib.platformer.levels.Level`, a mapping of generator options (the keys of
    ``generate:``), or None for the generator's defaults.  ``radius``, ``mode`` (small, large,
    fire or 0-2) and ``time_limit`` (ticks) override the level's settings; ``stall_ticks``
    truncates an episode when Mario's best x has not improved for that many ticks (as
    ``btc run --stall-ticks``).  ``world`` is the engine's world of the current episode.
    """

    metadata = {"render_modes": ["rgb_array", "ansi"], "render_fps": 25}  # 40 ms/frame, frames.py

    def __init__(
        self,
        level: Any = None,
        *,
        actions: str = "multibinary",
        radius: int | None = None,
        mode: str | int | None = None,
        time_limit: int | None = None,
        stall_ticks: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        if actions not in _ACTION_KINDS:
            raise BTError(
                f"actions must be one of {', '.join(_ACTION_KINDS)}, not {actions!r}",
                key="actions",
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise BTError(
                f"render_mode must be one of {', '.join(self.metadata['render_modes'])} or None, "
                f"not {render_mode!r}",
                key="render_mode",
            )
        self._changes: dict[str, Any] = {}
        if radius is not None:
            self._changes["radius"] = _check_int(radius, "radius", 0, MAX_RADIUS)
        if mode is not None:
            if isinstance(mode, str) and mode in MODES:
                self._changes["mode"] = MODES[mode]
            elif not isinstance(mode, bool) and isinstance(mode, int) and mode in MODE_NAMES:
                self._changes["mode"] = mode
            else:
                raise BTError(
                    f"mode must be small, large or fire (or 0, 1, 2), not {mode!r}", key="mode"
                )
        if time_limit is not None:
            self._changes["time_limit"] = _check_int(time_limit, "time_limit", 1, None)
        self.stall_ticks = (
            None if stall_ticks is None else _check_int(stall_ticks, "stall_ticks", 1, None)
        )
        self._levels = _Levels(level)
        self.actions = actions
        self.render_mode = render_mode

        # The spaces are fixed by the settings, which every level of the env shares except its
        # map: take them from the level of seed 0 (or the fixed level).
        self.level: Level = self._level(0)
        if self.level.radius < 0:
            raise BTError(
                f"the env observes a receptive field, and the level's perception "
                f"{self.level.perception!r} has none: give radius=N (or a level with "
                f"observation: {{radius: N}})",
                key="radius",
            )
        side = 2 * self.level.radius + 1
        self.radius = self.level.radius
        # Bounds of (x, y, xa, ya, time_left): x stays in [0, the finish line] (Mario.update
        # clamps it); |xa| < 1.2 * 0.89 / 0.11 = 9.71 (SPEED's push against the inertia 0.89)
        # and -15.2 <= ya < 3 / 0.15 = 20 (a stomp's 8 * -1.9; gravity 3 against 0.85,
        # MECHANICS.md section 2); Mario dies below the map's bottom + 32 px; the clock starts
        # at time_limit + 1 ticks.  Only y is not bounded by a rule (bounces above the map): it
        # is clipped to a map's height above it, which no level comes near.
        height = 16 * self.level.height
        self._mario_low = np.array([0, -height, -10, -16, 0], dtype=np.float32)
        self._mario_high = np.array(
            [16 * self.level.width, height + 64, 10, 20, self.level.time_limit + 1],
            dtype=np.float32,
        )
        self.observation_space = spaces.Dict(
            {
                "enemy": spaces.MultiBinary([side, side]),
                "obstacle": spaces.MultiBinary([side, side]),
                "flags": spaces.MultiBinary(len(FLAGS)),
                "mode": spaces.Discrete(3),
                "mario": spaces.Box(self._mario_low, self._mario_high, dtype=np.float32),
            }
        )
        self.action_space = (
            spaces.MultiBinary(len(BUTTONS))
            if actions == "multibinary"
            else spaces.Discrete(1 << len(BUTTONS))
        )
        self._area = side * side
        self._bytes = (2 * self._area + 2 + 7) // 8
        self._grids: dict[int, tuple[Any, Any, bool, bool]] = {}  # condition mask -> grids
        self.level_seed: int | None = None
        self.world: Any = None
        self._keys = 0
        self._over = True

    def _level(self, seed: int) -> Level:
        level = self._levels.level(seed)
        return level.replace(**self._changes) if self._changes else level

    # -- the Gymnasium API -------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode: with a generator level, the level of ``seed`` (or of a seed drawn
        from ``np_random`` when None).  No ``options`` are known."""
        super().reset(seed=seed)
        if options:
            raise BTError(
                f"reset() takes no options, got {', '.join(map(repr, options))}", key="options"
            )
        if self._levels.seeded:
            self.level_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
            self.level = self._level(self.level_seed)
        world = self.level.world()
        self.world = world
        self._ctx = PlatformerContext(world)
        self._start_x = world.start_x
        self._best_x = world.mario.x
        self._best_tick = 0
        self._score = _scorer(self.level.fitness, world.exit_x - world.start_x)
        self._stalled = False
        self._keys = 0
        self._gamma = self._fitness()
        self._over = world.status != GAME_RUNNING
        return self._observation(), self._info()

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Press the action's keys for one tick (one frame of the game)."""
        if self._over:
            raise BTError(
                "step() needs a running episode: call reset() first"
                + (" (this one has ended)" if self.world is not None else ""),
                key="step",
            )
        keys = action_to_keys(action, self.actions)
        world = self.world
        world.step(keys)
        self._keys = keys
        x = world.mario.x
        if x > self._best_x:  # as the episode loop (context.play_episode) keeps it
            self._best_x = x
            self._best_tick = world.tick
        before = self._gamma
        self._gamma = self._fitness()
        terminated = world.status != GAME_RUNNING
        truncated = False
        if (
            not terminated
            and self.stall_ticks is not None
            and world.tick - self._best_tick >= self.stall_ticks
        ):
            truncated = self._stalled = True
        self._over = terminated or truncated
        return self._observation(), self._gamma - before, terminated, truncated, self._info()

    def render(self) -> Any:
        """``rgb_array``: the camera's view as an RGB uint8 array (frames.draw_frame, 320 px
        wide, with the keys of the last step in the bar); ``ansi``: the view as text."""
        if self.render_mode is None or self.world is None:
            return None
        from btc.stdlib.platformer.frames import ascii_frame, draw_frame

        if self.render_mode == "ansi":
            return ascii_frame(self.world, self._keys)
        return np.asarray(draw_frame(self.world, self._keys).convert("RGB"))

    # -- the forward model ---------------------------------------------------------------------

    def clone_state(self) -> EnvState:
        """The episode now, to come back to with :meth:`restore_state`: the Mario AI
        Framework's forward model (``MarioForwardModel.clone``) for planning agents, like
        ALE's ``cloneState``.  An exact copy (snapshot.py): restored, the env plays on as it
        would have from here."""
        if self.world is None:
            raise BTError("clone_state() needs an episode: call reset() first", key="state")
        return EnvState(
            snapshot(self.world),
            self.level,
            self.level_seed,
            self._best_x,
            self._best_tick,
            self._gamma,
            self._stalled,
            self._keys,
        )

    def restore_state(self, state: EnvState) -> dict[str, Any]:
        """Go back to a state of :meth:`clone_state` (of this env; as often as wanted) and
        return its observation."""
        if not isinstance(state, EnvState):
            raise BTError(
                f"restore_state() takes a state of clone_state(), not {type(state).__name__}",
                key="state",
            )
        world = snapshot(state.world)  # the state stays as it was, for the next restore
        self.level = state.level
        self.level_seed = state.level_seed
        self.world = world
        self._ctx = PlatformerContext(world)
        self._start_x = world.start_x
        self._score = _scorer(self.level.fitness, world.exit_x - world.start_x)
        self._best_x = state.best_x
        self._best_tick = state.best_tick
        self._gamma = state.fitness
        self._stalled = state.stalled
        self._keys = state.keys
        self._over = state.stalled or world.status != GAME_RUNNING
        return self._observation()

    # -- what an episode gives ---------------------------------------------------------------

    def result(self) -> EpisodeResult:
        """The episode so far as :func:`~btc.stdlib.platformer.episode.run_episode` reports it
        (the same result for the same keys; no trace)."""
        world = self.world
        if world is None:
            raise BTError("result() needs an episode: call reset() first", key="result")
        return episode_result(
            world, self._best_x - self._start_x, self._score, stalled=self._stalled
        )

    def _fitness(self) -> float:
        world = self.world
        status = world.status
        return self._score(
            self._best_x - self._start_x,
            world.hits,
            world.kills,
            status == GAME_WIN,
            status == GAME_LOSE,
        )

    def _observation(self) -> dict[str, Any]:
        world = self.world
        mario = world.mario
        bits = observe(self._ctx, self.radius)  # the receptive field's conditions, trace order
        grids = self._grids.get(bits)
        if grids is None:
            grids = self._unpack(bits)
        enemy, obstacle, can_jump, can_shoot = grids
        return {
            "enemy": enemy.copy(),
            "obstacle": obstacle.copy(),
            "flags": np.array(
                [can_jump, can_shoot, mario.on_ground, mario.invulnerable > 0], dtype=np.int8
            ),
            "mode": np.int64(mario.mode),
            "mario": np.array(
                [
                    mario.x,
                    min(max(mario.y, self._mario_low[1]), self._mario_high[1]),
                    mario.xa,
                    mario.ya,
                    max(0, world.time_left_ms) // 30,
                ],
                dtype=np.float32,
            ),
        }

    def _unpack(self, bits: int) -> tuple[Any, Any, bool, bool]:
        """The grids and the two flags of a condition mask, kept for the next time it comes
        (a level shows a few thousand masks; unpacking costs more than the engine's tick)."""
        area = self._area
        side = 2 * self.radius + 1
        flat = np.unpackbits(
            np.frombuffer(bits.to_bytes(self._bytes, "little"), dtype=np.uint8),
            count=2 * area + 2,
            bitorder="little",
        ).view(np.int8)
        grids = (
            flat[:area].reshape(side, side),
            flat[area : 2 * area].reshape(side, side),
            bool(flat[2 * area]),
            bool(flat[2 * area + 1]),
        )
        if len(self._grids) >= 65536:  # bound the memory of a long training run
            self._grids.clear()
        self._grids[bits] = grids
        return grids

    def _info(self) -> dict[str, Any]:
        world = self.world
        status = world.status
        return {
            "status": "running" if status == GAME_RUNNING else _STATUS[status],
            "fitness": self._gamma,
            "distance": self._best_x - self._start_x,
            "ticks": world.tick,
            "kills": world.kills,
            "hurts": world.hits,
            "coins": world.coins,
            "mode": MODE_NAMES[world.mario.mode],
            "time_left": max(0, world.time_left_ms) // 30,
            "stalled": self._stalled,
            "level": self.level.name,
            "level_seed": self.level_seed,
        }


@dataclass(frozen=True)
class EnvState:
    """A saved episode of :class:`PlatformerEnv` (:meth:`PlatformerEnv.clone_state`)."""

    world: Any  # engine.World, never stepped (restoring steps a copy of it)
    level: Level
    level_seed: int | None
    best_x: float
    best_tick: int
    fitness: float
    stalled: bool
    keys: int


# -- trees as policies -------------------------------------------------------------------------


class ObservationContext:
    """What a tree ticks with when it sees only an observation of :class:`PlatformerEnv`:
    the vocabulary's conditions read from the ``enemy``/``obstacle`` grids and the flags.

    A condition outside the observed field (``enemy(3, 0)`` at radius 2) raises: the world
    (``policy(env.unwrapped.world)``) or a larger ``radius`` answers it."""

    __slots__ = ("keys", "_enemy", "_obstacle", "_can_jump", "_can_shoot", "_radius")

    def __init__(self) -> None:
        self.keys = 0
        self._enemy: list[list[int]] = []
        self._obstacle: list[list[int]] = []
        self._can_jump = False
        self._can_shoot = False
        self._radius = -1

    def load(self, observation: Mapping[str, Any]) -> None:
        enemy = np.asarray(observation["enemy"])
        self._radius = (enemy.shape[0] - 1) // 2
        self._enemy = enemy.tolist()  # lists: a condition is two list indexings
        self._obstacle = np.asarray(observation["obstacle"]).tolist()
        flags = observation["flags"]
        self._can_jump = bool(flags[0])
        self._can_shoot = bool(flags[1])
        self.keys = 0

    def _cell(self, grid: list[list[int]], name: str, dx: int, dy: int) -> bool:
        r = self._radius
        if -r <= dx <= r and -r <= dy <= r:
            return grid[r - dy][dx + r] == 1
        raise BTError(
            f"{name}({dx}, {dy}) is outside the observed field (radius {r}): make the env "
            f"with radius={max(abs(dx), abs(dy))}, or give the policy the world "
            f"(policy(env.unwrapped.world))",
            key="observation",
        )

    def enemy(self, dx: int, dy: int) -> bool:
        return self._cell(self._enemy, "enemy", dx, dy)

    def obstacle(self, dx: int, dy: int) -> bool:
        return self._cell(self._obstacle, "obstacle", dx, dy)

    def can_jump(self) -> bool:
        return self._can_jump

    def can_shoot(self) -> bool:
        return self._can_shoot

    def press(self, key: int) -> Status:
        self.keys |= key
        return SUCCESS


class TreePolicy:
    """A btc tree (``import platformer``) as a policy of :class:`PlatformerEnv`.

    ``tree``: a ``.bt`` path, a parsed :class:`btc.ast.Module`, or anything with
    ``.tick(ctx)`` (a compiled :class:`btc.Tree`, a :class:`btc.Interpreter`).  ``actions`` is
    the env's kind (``"multibinary"``, ``"discrete"``) or its action space.  ``policy(x)`` ticks
    the tree once and returns the action pressing the keys it pressed; ``x`` is an observation
    (the tree's conditions read from it) or the env's ``world`` (any condition; the same keys
    as ``btc run``).  Call :meth:`reset` when an episode starts (memory nodes forget).
    """

    def __init__(self, tree: Any, actions: Any = "multibinary") -> None:
        self.tree = _as_tree(tree)
        if isinstance(actions, spaces.MultiBinary):
            actions = "multibinary"
        elif isinstance(actions, spaces.Discrete):
            actions = "discrete"
        if actions not in _ACTION_KINDS:
            raise BTError(
                f"actions must be one of {', '.join(_ACTION_KINDS)} or the env's action space, "
                f"not {actions!r}",
                key="actions",
            )
        self.actions = actions
        self._tick = self.tree.tick if hasattr(self.tree, "tick") else self.tree
        self._seen = ObservationContext()
        self._world = PlatformerContext()

    def reset(self) -> None:
        """A new episode: forget the tree's state (as ``run_episode`` does first)."""
        if hasattr(self.tree, "reset"):
            self.tree.reset()

    def keys(self, observation_or_world: Any) -> int:
        """Tick the tree once; the key bitmask it pressed."""
        if isinstance(observation_or_world, Mapping):
            ctx: Any = self._seen
            ctx.load(observation_or_world)
        else:
            ctx = self._world
            ctx.world = observation_or_world
            ctx.keys = 0
        self._tick(ctx)
        return ctx.keys

    def __call__(self, observation_or_world: Any) -> Any:
        return keys_to_action(self.keys(observation_or_world), self.actions)


def _as_tree(tree: Any) -> Any:
    from btc.stdlib.platformer.vocabulary import vocabulary

    import btc

    if hasattr(tree, "tick"):
        return tree
    if isinstance(tree, btc.ast.Module):
        return btc.compile(tree, vocabularies=[vocabulary])
    if isinstance(tree, str | os.PathLike):
        from btc.files import read_text

        path = os.fspath(tree)
        module = btc.parse(read_text(path), filename=path)
        base = os.path.dirname(os.path.abspath(path))
        return btc.compile(module, vocabularies=[vocabulary], filename=path, base_path=base)
    if callable(tree):
        return tree  # f(ctx), as run_episode takes it
    raise BTError(
        f"a tree policy needs a .bt path, a btc module or a tree, not {type(tree).__name__}",
        key="tree",
    )


def register() -> None:
    """Register :data:`ENV_ID` with gymnasium (done on import; again is harmless)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point=f"{__name__}:PlatformerEnv")


register()
