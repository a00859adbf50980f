"""The Gymnasium environment ``btc/Platformer-v0`` and trees as its policies (docs/gym.md)."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

gymnasium = pytest.importorskip(
    "gymnasium", reason="the gym extra is not installed (pip install 'btc[gym]'; make test does)"
)
np = pytest.importorskip("numpy")

from btc.stdlib.platformer import load_level, run_episode, vocabulary  # noqa: E402
from btc.stdlib.platformer.context import PlatformerContext  # noqa: E402
from btc.stdlib.platformer.gym import (  # noqa: E402
    BUTTONS,
    ENV_ID,
    PlatformerEnv,
    TreePolicy,
    action_to_keys,
    keys_to_action,
)
from btc.stdlib.platformer.levels import load_spec  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import btc  # noqa: E402
from btc.cli import main  # noqa: E402
from btc.errors import BTError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MARIO = str(ROOT / "examples" / "mario.bt")
TESTBEDS = [str(ROOT / "examples" / f"testbed{i}.yaml") for i in (1, 2, 3)]
NOTCHLIKE = str(ROOT / "examples" / "generated" / "notchlike.yaml")
GAPS = {"length": 80, "difficulty": 2, "gaps": True, "enemies": "mixed"}


def play(env, choose, *, seed=None):
    """Play one episode; (rewards, last info, number of steps)."""
    observation, info = env.reset(seed=seed)
    rewards = []
    done = False
    while not done:
        observation, reward, terminated, truncated, info = env.step(choose(observation))
        rewards.append(reward)
        done = terminated or truncated
    return rewards, info


def random_actions(env, seed):
    rng = np.random.default_rng(seed)

    def choose(_observation):
        action = rng.integers(0, 2, len(BUTTONS)).astype(np.int8)
        action[1] = rng.random() < 0.7  # mostly right, so that episodes get somewhere
        return action

    return choose


def mario_tree():
    return btc.compile(Path(MARIO).read_text(), vocabularies=[vocabulary])


# -- the Gymnasium contract ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"level": TESTBEDS[1]},
        {"level": NOTCHLIKE, "actions": "discrete"},
        {"level": GAPS, "radius": 3, "render_mode": "rgb_array"},
        {"level": TESTBEDS[0], "render_mode": "ansi", "mode": "small"},
    ],
    ids=["generator", "map", "yaml-generator-discrete", "mapping-radius3-rgb", "ansi"],
)
def test_check_env_passes_without_warnings(kwargs):
    env = gymnasium.make(ENV_ID, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings are failures too
        check_env(env.unwrapped)


def test_make_imports_the_module_by_the_module_colon_id_form(tmp_path):
    # Gymnasium 1.x has no plugin entry points: the module:id form imports what registers.
    code = (
        "import gymnasium\n"
        "env = gymnasium.make('btc.stdlib.platformer.gym:btc/Platformer-v0',"
        " level={'length': 50})\n"
        "observation, info = env.reset(seed=1)\n"
        "print(info['level'])\n"
    )
    # cwd: not the checkout's root, whose btc/ would shadow the installed package
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "generated@1"


def test_import_without_gymnasium_says_what_to_install(tmp_path):
    code = (
        "import sys\n"
        "sys.modules['gymnasium'] = None\n"  # as if it were not installed
        "import btc.stdlib.platformer.gym\n"
    )
    # cwd: not the checkout's root, whose btc/ would shadow the installed package
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode != 0
    assert "ImportError" in done.stderr and "pip install 'btc[gym]'" in done.stderr


def test_spaces_are_the_documented_layout():
    env = PlatformerEnv(TESTBEDS[0], radius=3)
    space = env.observation_space
    assert space["enemy"].shape == space["obstacle"].shape == (7, 7)
    assert space["flags"].shape == (4,)
    assert space["mode"].n == 3
    assert space["mario"].shape == (5,)
    assert env.action_space == gymnasium.spaces.MultiBinary(5)
    assert PlatformerEnv(actions="discrete").action_space == gymnasium.spaces.Discrete(32)


def test_random_play_stays_in_the_observation_space():
    env = PlatformerEnv(GAPS)
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        choose = random_actions(env, seed)
        done = False
        while not done:
            observation, _, terminated, truncated, _ = env.step(choose(observation))
            assert env.observation_space.contains(observation)
            done = terminated or truncated


# -- observations -------------------------------------------------------------------------------


def test_grids_hold_the_vocabularys_condition_values():
    env = PlatformerEnv(TESTBEDS[1])
    observation, _ = env.reset()
    tree = mario_tree()
    tree.reset()
    ctx = PlatformerContext(env.world)
    r = env.radius
    for _ in range(300):
        ctx.world = env.world
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                assert observation["enemy"][r - dy, dx + r] == ctx.enemy(dx, dy)
                assert observation["obstacle"][r - dy, dx + r] == ctx.obstacle(dx, dy)
        mario = env.world.mario
        assert list(observation["flags"]) == [
            ctx.can_jump(),
            ctx.can_shoot(),
            mario.on_ground,
            mario.invulnerable > 0,
        ]
        assert observation["mode"] == mario.mode
        assert observation["mario"][0] == np.float32(mario.x)
        ctx.keys = 0
        tree.tick(ctx)
        observation, *_ = env.step(keys_to_action(ctx.keys))


def test_actions_press_the_buttons_in_the_frameworks_order():
    assert BUTTONS == ("left", "right", "crouch", "shoot", "jump")
    assert action_to_keys(np.array([0, 1, 0, 0, 1])) == 2 | 16  # RIGHT | JUMP
    assert action_to_keys((False, True, False, False, False)) == 2
    assert action_to_keys(np.array([1, 0, 0, 1, 0], dtype=bool)) == 1 | 8  # LEFT | SPEED
    for keys in range(32):
        assert action_to_keys(keys_to_action(keys)) == keys
        assert action_to_keys(keys_to_action(keys, "discrete"), "discrete") == keys


# -- seeds and levels ---------------------------------------------------------------------------


def test_reset_with_a_seed_plays_the_generators_level_of_that_seed():
    env = PlatformerEnv(NOTCHLIKE)
    for seed in (0, 7, 123):
        _, info = env.reset(seed=seed)
        assert env.level == load_spec(f"{NOTCHLIKE}@{seed}")  # rows and every setting
        assert info["level"] == f"notchlike@{seed}" and info["level_seed"] == seed


def test_reset_with_the_same_seed_replays_the_same_episode():
    def episode(env, seed):
        rewards, info = play(env, random_actions(env, 5), seed=seed)
        return rewards, info, env.level.rows

    env = PlatformerEnv(GAPS)
    first = episode(env, 11)
    episode(env, 12)
    assert episode(env, 11) == first
    assert episode(PlatformerEnv(GAPS), 11) == first
    assert episode(env, 12)[2] != first[2]  # another seed, another level


def test_unseeded_resets_follow_the_first_seed():
    def levels(env):
        env.reset(seed=3)
        return [env.reset()[1]["level_seed"] for _ in range(4)]

    seeds = levels(PlatformerEnv())
    assert seeds == levels(PlatformerEnv())
    assert len(set(seeds)) == 4


def test_a_fixed_map_ignores_the_seed():
    env = PlatformerEnv(TESTBEDS[0])
    first, _ = env.reset(seed=1)
    rows = env.level.rows
    again, info = env.reset(seed=2)
    assert env.level.rows == rows and info["level_seed"] is None
    assert all(np.array_equal(first[k], again[k]) for k in first)


def test_a_seeded_spec_or_mapping_is_one_fixed_level():
    env = PlatformerEnv(f"{NOTCHLIKE}@4")
    env.reset(seed=9)
    assert env.level.rows == load_spec(f"{NOTCHLIKE}@4").rows
    env = PlatformerEnv({**GAPS, "seed": 4})
    env.reset(seed=9)
    assert env.level.name == "generated@4"


# -- reward, termination, truncation ------------------------------------------------------------


@pytest.mark.parametrize("level", [TESTBEDS[2], GAPS], ids=["testbed3", "gaps"])
def test_the_return_is_the_episodes_fitness(level):
    env = PlatformerEnv(level)
    outcomes = set()
    for seed in range(4):
        rewards, info = play(env, random_actions(env, seed), seed=seed)
        assert sum(rewards) == pytest.approx(info["fitness"], abs=1e-9)
        assert env.result().fitness == info["fitness"]
        outcomes.add(info["status"])
    assert "dead" in outcomes  # deaths (negative rewards) were among them


def test_a_hurt_costs_reward():
    env = PlatformerEnv(TESTBEDS[1])
    _, info = env.reset()
    length = env.world.exit_x - env.world.start_x
    scale = 1 - env.level.fitness.epsilon
    while info["hurts"] == 0:
        before = info["distance"]
        _, reward, terminated, _, info = env.step(keys_to_action(2))  # right, into the goombas
        assert not terminated
    progress_alone = (info["distance"] - before) / length * scale
    assert reward < progress_alone - 1e-6  # the hurt took its share of the fitness


def test_the_game_clock_terminates_and_stalls_truncate():
    env = PlatformerEnv(TESTBEDS[0], time_limit=40)
    rewards, info = play(env, lambda _: keys_to_action(2))
    assert info["status"] == "timeout" and not info["stalled"] and len(rewards) == 40

    env = PlatformerEnv(TESTBEDS[0], stall_ticks=25)
    observation, _ = env.reset()
    steps = 0
    while True:
        observation, _, terminated, truncated, info = env.step(keys_to_action(0))
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and info["stalled"] and steps == 25
    assert env.result() == run_episode(lambda ctx: None, env.level, stall_ticks=25)


def test_max_episode_steps_truncates_like_max_ticks():
    env = gymnasium.make(ENV_ID, level=TESTBEDS[0], max_episode_steps=100)
    policy = TreePolicy(MARIO)
    policy.reset()
    rewards, info = play(env, policy)
    assert len(rewards) == 100
    expected = run_episode(mario_tree(), load_level(TESTBEDS[0]), max_ticks=100)
    assert env.unwrapped.result() == expected
    assert sum(rewards) == pytest.approx(expected.fitness, abs=1e-9)


# -- the forward model --------------------------------------------------------------------------


def test_a_restored_state_plays_on_as_the_original():
    env = PlatformerEnv(GAPS)
    env.reset(seed=2)
    choose = random_actions(env, 1)
    for _ in range(60):
        env.step(choose(None))
    state = env.clone_state()
    rest = [choose(None) for _ in range(400)]

    def play_rest(observation):
        steps = []
        for action in rest:
            observation, reward, terminated, truncated, info = env.step(action)
            steps.append((reward, terminated, truncated, info))
            if terminated or truncated:
                break
        return steps, env.result()

    first = play_rest(None)
    for _ in range(2):  # a state can be restored again and again
        observation = env.restore_state(state)
        assert env.observation_space.contains(observation)
        assert play_rest(observation) == first


def test_restoring_a_state_of_another_level_brings_that_level_back():
    env = PlatformerEnv(GAPS)
    env.reset(seed=5)
    env.step(keys_to_action(2))
    state = env.clone_state()
    env.reset(seed=6)
    env.restore_state(state)
    assert env.level.name == "generated@5" and env.world.tick == 1
    with pytest.raises(btc.BTError, match="clone_state"):
        env.restore_state("a state")


# -- trees as policies --------------------------------------------------------------------------


@pytest.mark.parametrize("level", TESTBEDS, ids=["testbed1", "testbed2", "testbed3"])
def test_a_tree_through_the_env_plays_as_btc_run(level, capsys):
    assert main(["run", MARIO, level, "--json"]) == 0
    expected = json.loads(capsys.readouterr().out)

    env = gymnasium.make(ENV_ID, level=level)
    for source in ("observation", "world"):
        policy = TreePolicy(MARIO, env.action_space)
        policy.reset()
        base = env.unwrapped

        def from_world(_observation, policy=policy, base=base):
            return policy(base.world)

        rewards, info = play(env, policy if source == "observation" else from_world)
        result = env.unwrapped.result().to_json()
        for key in ("status", "fitness", "distance", "ticks", "kills", "hurts", "mode"):
            assert result[key] == expected[key], (source, key)
        assert sum(rewards) == pytest.approx(expected["fitness"], abs=1e-9)
        assert info["fitness"] == expected["fitness"]


def test_a_tree_policy_with_discrete_actions_gives_the_same_episode():
    level = load_spec(f"{NOTCHLIKE}@3")
    expected = run_episode(mario_tree(), level)
    env = PlatformerEnv(level, actions="discrete")
    policy = TreePolicy(mario_tree(), "discrete")
    policy.reset()
    play(env, policy)
    assert env.result() == expected


def test_an_interpreted_tree_is_a_policy_too():
    module = btc.parse(Path(MARIO).read_text(), filename=MARIO)
    interpreted = TreePolicy(btc.Interpreter(module, vocabularies=[vocabulary]))
    compiled = TreePolicy(module)
    env = PlatformerEnv(TESTBEDS[2])
    observation, _ = env.reset()
    for policy in (interpreted, compiled):
        policy.reset()
    done = False
    while not done:
        keys = interpreted.keys(observation)
        assert compiled.keys(observation) == keys
        observation, _, terminated, truncated, _ = env.step(keys_to_action(keys))
        done = terminated or truncated
    assert env.result().status == "win"


def test_memory_nodes_restart_with_reset():
    # sequence* remembers its running child across ticks: reset() makes episodes equal.
    source = "import platformer\ntree main: sequence*(repeat(30) right, repeat(20) jump)\n"
    policy = TreePolicy(btc.parse(source))
    env = PlatformerEnv(TESTBEDS[0], time_limit=120)
    results = []
    for _ in range(2):
        policy.reset()
        play(env, policy)
        results.append(env.result())
    assert results[0] == results[1]


def test_a_condition_outside_the_observed_field_is_a_clear_error():
    policy = TreePolicy(btc.parse("import platformer\ntree main: sequence(enemy(3, 0), jump)\n"))
    env = PlatformerEnv(TESTBEDS[1])
    observation, _ = env.reset()
    with pytest.raises(btc.BTError, match=r"enemy\(3, 0\) is outside the observed field"):
        policy(observation)
    policy(env.world)  # the world answers any cell
    assert PlatformerEnv(TESTBEDS[1], radius=3).reset()[0]["enemy"].shape == (7, 7)


# -- pictures and bad input ---------------------------------------------------------------------


def test_render_modes():
    env = PlatformerEnv(TESTBEDS[0], render_mode="rgb_array")
    env.reset()
    env.step(keys_to_action(2))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (16 * 16 + 14, 320, 3)
    env = PlatformerEnv(TESTBEDS[0], render_mode="ansi")
    env.reset()
    text = env.render()
    assert "M" in text and text.startswith("t=0")
    assert PlatformerEnv(TESTBEDS[0]).render() is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"actions": "buttons"}, "actions must be one of multibinary, discrete"),
        ({"mode": "giant"}, "mode must be small, large or fire"),
        ({"radius": 9}, "'radius' must be between 0 and 8"),
        ({"level": {"lenght": 60}}, "unknown generator option 'lenght' \\(did you mean 'length'"),
        ({"level": {"difficulty": 7}}, "'level.difficulty' must be between 0 and 4"),
        ({"level": 3}, "level must be a path"),
        ({"render_mode": "human"}, "render_mode must be one of rgb_array, ansi"),
    ],
)
def test_bad_arguments_are_bt_errors(kwargs, match):
    with pytest.raises(btc.BTError, match=match):
        PlatformerEnv(**kwargs)


def test_a_missing_level_file_is_named(tmp_path):
    missing = str(tmp_path / "nope.yaml")
    with pytest.raises(btc.BTError) as caught:
        PlatformerEnv(missing)
    assert caught.value.filename == missing


def test_bad_steps_are_bt_errors():
    env = PlatformerEnv(TESTBEDS[0], time_limit=5)
    with pytest.raises(btc.BTError, match="call reset"):
        env.step(keys_to_action(0))
    env.reset()
    for bad in (
        [1, 0, 1],
        [0, 2, 0, 0, 0],
        np.array([0.0, 1.0, 0.0, 0.0, 0.0]),
        np.zeros((1, 5), dtype=np.int8),
        [[0, 1, 0, 0, 0]],
        "right",
        3,
    ):
        with pytest.raises(btc.BTError, match="action"):
            env.step(bad)
    play(env, lambda _: keys_to_action(2))
    with pytest.raises(btc.BTError, match="has ended"):
        env.step(keys_to_action(2))
    discrete = PlatformerEnv(TESTBEDS[0], actions="discrete")
    discrete.reset()
    for bad in (32, -1, 1.5, True):
        with pytest.raises(btc.BTError, match="Discrete"):
            discrete.step(bad)


def test_the_docs_example_runs_and_prints_what_it_says(capsys, monkeypatch):
    text = (ROOT / "docs" / "gym.md").read_text(encoding="utf-8")
    example = text.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(ROOT)  # the example names examples/... relative to the checkout
    exec(compile(example, "docs/gym.md", "exec"), {})
    assert capsys.readouterr().out == "win 1.0 1.0\n"


def test_a_level_without_a_receptive_field_is_refused_unless_a_radius_is_given(tmp_path):
    path = tmp_path / "derived.yaml"
    path.write_text(
        "map_text: |\n  --------\n  -M----F-\n  XXXXXXXX\nobservation: {perception: derived}\n"
    )
    with pytest.raises(BTError, match="perception 'derived' has none: give radius=N"):
        PlatformerEnv(str(path))
    assert PlatformerEnv(str(path), radius=2).reset()[0]["enemy"].shape == (5, 5)
