"""Learning from demonstrations: the imitation tree (stdlib/learner/imitation.py) and
`btc learn --demo`."""

from __future__ import annotations

import random
import re

import pytest
from btc.stdlib.learner.fitness import module_importing
from btc.stdlib.learner.imitation import (
    Example,
    Relabelled,
    accuracy,
    dagger,
    imitate,
    induce,
    relabel,
)
from btc.stdlib.platformer import load_level, run_episode, vocabulary
from btc.stdlib.platformer.demo import write_demo
from btc.stdlib.platformer.engine import JUMP
from btc.stdlib.platformer.vocabulary import ACTION_KEYS

import btc
from btc.cli import main

CONDITIONS = load_level("examples/testbed1.yaml").conditions
ACTIONS = vocabulary.instances("action")
KEYS = ACTION_KEYS
INDEX = {
    btc.format(module_importing(c)).splitlines()[-1].split(": ", 1)[1]: i
    for i, c in enumerate(CONDITIONS)
}


def bit(text: str) -> int:
    return 1 << INDEX[text]


def synthetic(rule, n: int = 3000, seed: int = 1) -> list[Example]:
    """Ticks with random conditions and the keys ``rule(mask)`` presses."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        mask = rng.getrandbits(len(CONDITIONS))
        out.append(Example(mask, rule(mask)))
    return out


def test_induce_recovers_a_dnf_per_key_and_the_common_literal_is_tested_once():
    can_jump, wall, gap = bit("can_jump"), bit("obstacle(1, 0)"), bit("obstacle(1, -1)")
    enemy = bit("enemy(1, 0)")

    def demo(mask: int) -> int:
        keys = 0
        if mask & can_jump and (mask & wall or not mask & gap):
            keys |= KEYS["jump"]
        if not mask & enemy:
            keys |= KEYS["right"]
        return keys

    examples = synthetic(demo)
    tree = induce(examples, CONDITIONS, ACTIONS, max_terms=2, max_literals=2)
    text = btc.format(module_importing(tree))
    assert "can_jump" in text and text.count("can_jump") == 1  # hoisted out of both terms
    assert "jump" in text and "right" in text
    assert "shoot" not in text and "left" not in text  # never pressed: no subtree
    imitation = accuracy(tree, examples, CONDITIONS)
    assert imitation.exact == 1.0
    assert imitation.ticks == len(examples)


def test_accuracy_counts_the_ticks_where_the_tree_presses_exactly_the_demo_keys():
    right = btc.parse("import platformer\ntree main: right").trees[0].body
    examples = [Example(0, KEYS["right"])] * 3 + [Example(0, KEYS["right"] | KEYS["jump"])]
    imitation = accuracy(right, examples, CONDITIONS)
    assert imitation.exact == 0.75
    assert imitation.per_key["right"] == 1.0
    assert imitation.per_key["jump"] == 0.75


def test_a_key_pressed_on_most_ticks_is_learned_as_its_exceptions():
    wall = bit("obstacle(1, 0)")
    # A wall on a fifth of the ticks: RIGHT is down on most of them.
    examples = [e if random.Random(i).random() < 0.2 else Example(e.mask & ~wall, e.keys)
                for i, e in enumerate(synthetic(lambda m: 0))]  # fmt: skip
    examples = [Example(e.mask, 0 if e.mask & wall else KEYS["right"]) for e in examples]
    tree = induce(examples, CONDITIONS, ACTIONS)
    assert (
        btc.format(module_importing(tree)).splitlines()[-1]
        == "tree main: fallback(obstacle(1, 0), right)"
    )


def test_imitate_keeps_the_size_that_plays_best_not_the_most_accurate():
    examples = synthetic(lambda m: KEYS["right"] | (KEYS["jump"] if m & 1 else 0))
    calls = []

    def fitness(trees):
        calls.append(list(trees))
        return [
            1.0 if btc.ast.size(t) == min(btc.ast.size(u) for u in trees) else 0.5 for t in trees
        ]

    tree, imitation, tried = imitate(examples, CONDITIONS, ACTIONS, fitness)
    assert len(calls) == 1 and len(tried) == len(calls[0])
    assert btc.ast.size(tree) == min(nodes for _, nodes, _, _ in tried)
    assert imitation.tree == tree


def test_induce_refuses_no_examples():
    with pytest.raises(ValueError):
        induce([], CONDITIONS, ACTIONS)


# -- DAgger: the planner labels the states the tree visits -------------------------------------

#: Running right falls into the gap: the tree visits states the planner never would.
GAP_MAP = "\n".join(["-" * 60] * 13 + ["--M" + "-" * 54 + "F--", "X" * 20 + "-" * 4 + "X" * 36])


def test_relabel_labels_every_state_the_tree_visits_with_the_planners_keys(tmp_path):
    path = tmp_path / "gap.txt"
    path.write_text(GAP_MAP + "\n")
    level = load_level(str(path))
    right = next(a for a in ACTIONS if a.name == "right")
    played = run_episode(btc.compile(module_importing(right), vocabularies=[vocabulary]), level,
                         trace=True)  # fmt: skip
    assert played.status == "dead"
    labelled = relabel(right, [level], budget=100, every=1)
    assert labelled.episodes == 1 and labelled.ticks == played.ticks
    # the tree's own states, observed before each tick, as the learner's trace records them
    assert [e.mask for e in labelled.examples] == list(played.trace.conditions)
    assert any(e.keys & JUMP for e in labelled.examples)  # the planner would jump the gap
    assert labelled.simulations > 0
    assert relabel(right, [level], budget=100, every=1) == labelled  # deterministic


def test_relabel_every_nth_tick(tmp_path):
    path = tmp_path / "gap.txt"
    path.write_text(GAP_MAP + "\n")
    level = load_level(str(path))
    right = next(a for a in ACTIONS if a.name == "right")
    every = relabel(right, [level], budget=50, every=1).examples
    third = relabel(right, [level], budget=50, every=3).examples
    assert [e.mask for e in third] == [e.mask for e in every[::3]]
    with pytest.raises(ValueError):
        relabel(right, [level], every=0)


def test_dagger_adds_the_relabelled_ticks_and_keeps_the_tree_that_plays_best():
    can_jump, wall = bit("can_jump"), bit("obstacle(1, 0)")
    demo = synthetic(lambda m: KEYS["right"], n=500)  # the demonstrator never jumps
    # the teacher, asked where the tree went, jumps at walls
    extra = synthetic(lambda m: KEYS["jump"] if m & can_jump and m & wall else 0, n=2000, seed=2)
    labels = []

    def label(tree):
        labels.append(tree)
        return Relabelled(extra, 1, 100, 7)

    def plays(trees):  # a tree that jumps plays better
        return [1.0 if "jump" in btc.format(module_importing(t)) else 0.2 for t in trees]

    tree, imitation, _, rounds = dagger(demo, CONDITIONS, ACTIONS, plays, label, 2)
    assert [r.round for r in rounds] == [0, 1, 2]
    assert [r.added for r in rounds] == [0, 2000, 2000]
    assert [r.examples for r in rounds] == [500, 2500, 4500]
    assert rounds[0].fitness == 0.2 and rounds[1].fitness == 1.0
    assert "jump" in btc.format(module_importing(tree)) and imitation.ticks == 2500  # round 1
    assert labels[0] == imitate(demo, CONDITIONS, ACTIONS, plays)[0]  # round 0's tree played


def test_dagger_keeps_plain_imitation_when_relabelling_plays_no_better():
    demo = synthetic(lambda m: KEYS["right"], n=500)
    extra = synthetic(lambda m: KEYS["left"], n=2000, seed=2)

    def same(trees):
        return [0.5] * len(trees)

    tree, _, _, rounds = dagger(
        demo, CONDITIONS, ACTIONS, same, lambda t: Relabelled(extra, 1, 1, 1), 1
    )
    assert tree == imitate(demo, CONDITIONS, ACTIONS, same)[0]
    assert len(rounds) == 2


# -- btc learn --demo --------------------------------------------------------------------------

SMALL = """\
name: small
generate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1500
"""


@pytest.fixture
def demos(tmp_path):
    """Two demonstrations of examples/mario.bt on a small generated level (seeds 1, 2)."""
    level_path = tmp_path / "small.yaml"
    level_path.write_text(SMALL)
    tree = btc.compile(open("examples/mario.bt").read(), vocabularies=[vocabulary])
    paths = []
    for seed in (1, 2):
        level = load_level(str(level_path), seed=seed)
        result = run_episode(tree, level, trace=True)
        path = tmp_path / f"demo{seed}.jsonl"
        write_demo(
            str(path),
            level=level,
            level_path=str(level_path),
            seed=seed,
            agent="tree:examples/mario.bt",
            trace=result.trace,
            result=result,
        )
        paths.append(str(path))
    return paths


def test_learn_from_demos_starts_from_the_imitation_tree_and_reports_its_accuracy(demos, tmp_path):
    out = tmp_path / "imitated.bt"
    code = main(["learn", "-q", "--workers", "1", "--budget", "300", "--no-timing", "-o", str(out),
                 *_demo_flags(demos)])  # fmt: skip
    assert code in (0, 1)
    text = out.read_text()
    assert "# demonstrations: 2 file(s)" in text
    assert re.search(r"^# imitation: the start tree \(\d+ nodes\) presses exactly", text, re.M)
    assert re.search(r"^# imitation: the tree written presses exactly .* of ticks", text, re.M)
    assert "small.yaml@1" in text and "small.yaml@2" in text  # the demos' levels were learned
    assert "--demo" in re.search(r"^# command: (.*)$", text, re.M).group(1)
    # The same run again is byte-identical.
    again = tmp_path / "again.bt"
    main(["learn", "-q", "--workers", "1", "--budget", "300", "--no-timing", "-o", str(again),
          *_demo_flags(demos)])  # fmt: skip
    assert again.read_text().replace("again.bt", "imitated.bt") == text


def test_learn_demo_errors(demos, tmp_path, capsys):
    out = str(tmp_path / "x.bt")
    assert main(["learn", "-o", out, "--method", "gp", *_demo_flags(demos)]) == 2
    assert "--method gp" in capsys.readouterr().err
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"format": "nope"}\n')
    assert main(["learn", "-o", out, "--demo", str(bad)]) == 2
    assert "bad.jsonl:1" in capsys.readouterr().err
    assert not (tmp_path / "x.bt").exists()


def test_learn_refuses_a_demo_whose_map_was_edited_since_it_was_recorded(demos, tmp_path, capsys):
    # issue 21: the learn path checks level.digest as demo.level() does (docs/demos.md)
    level = tmp_path / "small.yaml"
    level.write_text(SMALL.replace("length: 60", "length: 61"))  # another map, the same path
    out = tmp_path / "x.bt"
    assert main(["learn", "-o", str(out), *_demo_flags(demos)]) == 2  # the demos' levels
    err = capsys.readouterr().err
    assert err.startswith(f"{demos[0]}:1: error: the level ") and "digest differs" in err
    assert main(["learn", f"{level}@2", "-o", str(out), *_demo_flags(demos)]) == 2  # named as LEVEL
    assert capsys.readouterr().err.startswith(f"{demos[1]}:1: error: the level ")  # seed 2's demo
    assert not out.exists()


def test_learn_takes_demos_recorded_on_other_levels_than_the_training_levels(demos, tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text(SMALL.replace("length: 60", "length: 61"))
    (tmp_path / "small.yaml").write_text(SMALL.replace("length: 60", "length: 62"))
    out = tmp_path / "x.bt"
    code = main(["learn", "-q", str(other), "-o", str(out), "--workers", "1", "--budget", "50",
                 *_demo_flags(demos)])  # fmt: skip
    assert code in (0, 1) and "# demonstrations: 2 file(s)" in out.read_text()


def _demo_flags(demos: list[str]) -> list[str]:
    """``--demo A --demo B``: one flag per file (issue 24: --demo is not greedy)."""
    return [word for demo in demos for word in ("--demo", demo)]


def test_learn_dagger_relabels_and_reports_its_rounds(demos, tmp_path):
    out = tmp_path / "dagger.bt"
    code = main(["learn", "-q", "--workers", "1", "--budget", "200", "--no-timing", "-o", str(out),
                 "--dagger", "2", *_demo_flags(demos)])  # fmt: skip
    assert code in (0, 1)
    text = out.read_text()
    assert re.search(r"^# dagger: 2 rounds, [\d,]+ states the imitation trees visited", text, re.M)
    assert re.search(r"^# dagger: training fitness by round [\d.]+, [\d.]+, [\d.]+ ", text, re.M)
    assert "--dagger 2" in re.search(r"^# command: (.*)$", text, re.M).group(1)
    again = tmp_path / "again.bt"
    main(["learn", "-q", "--workers", "1", "--budget", "200", "--no-timing", "-o", str(again),
          "--dagger", "2", *_demo_flags(demos)])  # fmt: skip
    assert again.read_text().replace("again.bt", "dagger.bt") == text


def test_learn_dagger_needs_demos(tmp_path, capsys):
    out = tmp_path / "x.bt"
    assert main(["learn", "examples/testbed1.yaml", "-o", str(out), "--dagger", "1"]) == 2
    err = capsys.readouterr().err
    assert "--dagger" in err and "--demo" in err and "Traceback" not in err
    assert not out.exists()
