"""Fuzz targets, one per input format (issue 13): for any mutation of a real input, reading it
raises a BTError or nothing, never another exception, and what is read goes on through the
next stage (check, compile, tick, convert) the same way.

The default run keeps a few dozen examples per target; ``BTC_FUZZ_EXAMPLES=5000 pytest
tests/language/test_hostile_fuzz.py`` (or ``-m slow`` for the long profile below) runs more.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path

import pytest
from btc.stdlib.learner import checkpoint
from btc.stdlib.platformer.levels import load_level
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import btc
from btc.convert.json import from_json, to_json
from btc.errors import BTError
from btc.parser import parse

ROOT = Path(__file__).parents[2]
EXAMPLES = int(os.environ.get("BTC_FUZZ_EXAMPLES", "40"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
LONG = settings(FUZZ, max_examples=max(EXAMPLES, 2000))

BT_SEEDS = [
    "import platformer\ntree main:\n    fallback:\n        sequence(enemy(1, 0), shoot)\n"
    "        jump_gap\n        right\n\ntree jump_gap: sequence*(not obstacle(1, -1), jump)\n",
    "import platformer\ntree main: parallel(1, repeat(3) jump, retry(2) right, enemy(2, -1))\n",
    # a string and a float for the pieces to land in (issue 21: "\ud800" in a string)
    'tree main: sequence(say("hi \\u00e9", 2.5), right)\n',
]
YAML_SEEDS = [p.read_text() for p in sorted((ROOT / "examples").glob("testbed*.yaml"))]
PIECES = list("[]{}()&*!|>:,-#\"'\\ \t\n0123456789abxyz_\x00\x07\u00e9\ud7ff")
PIECES += ["!!python/object:os.system", "!!int", "*a", "&a", "<<: ", "tree", "sequence*("]
PIECES += ["\n    ", '"\\ud800"', "9" * 5000, "1e999", "NaN", "[" * 50, "{" * 50, "null"]
PIECES += ["\\ud800", "\\udc00", '"\\ud83d\\ude00"', "9" * 310]  # issue 21


def mutate(draw, text: str) -> str:
    for _ in range(draw(st.integers(1, 6))):
        where = draw(st.integers(0, max(0, len(text) - 1)))
        action = draw(st.sampled_from(["insert", "delete", "replace"]))
        if action == "insert":
            text = text[:where] + draw(st.sampled_from(PIECES)) + text[where:]
        elif action == "delete":
            text = text[:where] + text[where + draw(st.integers(1, 8)) :]
        else:
            text = text[:where] + draw(st.sampled_from(PIECES)) + text[where + 1 :]
    return text


@st.composite
def mutated(draw, seeds: list[str]) -> str:
    return mutate(draw, draw(st.sampled_from(seeds)))


def json_seeds() -> list[str]:
    return [to_json(parse(text)) for text in BT_SEEDS]


def checkpoint_seed(tmp: Path) -> str:
    from btc.stdlib.learner.fitness import Outcome

    path = tmp / "seed.ckpt"
    tree = parse(BT_SEEDS[0]).root.body
    checkpoint.save(
        path,
        settings={"levels": ["examples/testbed1.yaml"], "options": {"seed": 1, "tau": 5}},
        entries=[(tree, 0, Outcome(0.5, False, 100, "timeout", 12.0)), (None, 0, Outcome(0, 0, 0))],
        elapsed=1.5,
    )
    return path.read_text()


def through_bt(text: str) -> None:
    """Parse, check, compile and tick ``text``: BTErrors only."""
    try:
        module = parse(text, filename="fuzz.bt")
    except BTError as e:
        e.render()
        return
    # what parses can be written out as UTF-8 files (issue 21: a lone surrogate could not)
    btc.format(module).encode("utf-8")
    if module.trees:
        to_json(module).encode("utf-8")
    try:
        tree = btc.compile(module)
    except BTError as e:
        e.render()
        return
    from btc.stdlib.platformer.episode import run_episode

    level = load_level(ROOT / "examples" / "testbed1.yaml")
    try:
        run_episode(tree, level, max_ticks=5)
    except BTError as e:
        e.render()


def _bt_target(text: str) -> None:
    through_bt(text)


@FUZZ
@given(mutated(BT_SEEDS))
@example('tree main: say("a\\ud800")\n')  # issue 21: parsed, then not writable as JSON
def test_fuzz_bt_source(text):
    _bt_target(text)


@FUZZ
@given(mutated(json_seeds()))
def test_fuzz_json(text):
    try:
        module = from_json(text, "fuzz.json")
    except BTError as e:
        e.render()
        return
    if module.trees:  # what reads writes back as .bt that parses to the same trees
        source = btc.format(module)
        assert parse(source).trees == module.trees
        through_bt(source)


@FUZZ
@given(mutated(YAML_SEEDS))
def test_fuzz_yaml_level(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("yaml") / "level.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        load_level(path)
    except BTError as e:
        assert len(e.render()) < 5_000
        assert e.filename is not None


@FUZZ
@given(st.data())
def test_fuzz_checkpoint(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("ckpt")
    text = data.draw(st.builds(lambda t: t, st.just(checkpoint_seed(tmp))))
    text = mutate(data.draw, text)
    path = tmp / "fuzz.ckpt"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        checkpoint.load(path)
    except BTError as e:
        e.render()


@functools.cache
def demo_seed(tmp: Path) -> str:
    from btc.cli import main

    path = tmp / "seed.jsonl"
    level = str(ROOT / "examples" / "testbed1.yaml")
    argv = ["play", level, "--agent", "keys:R*3", "--max-ticks", "3", "--record", str(path)]
    assert main(argv) == 0
    return path.read_text()


#: Demo lines are read by their own JSON reader: deep nesting and floats too large go there too.
DEMO_PIECES = PIECES + ["[" * 3000, '{"a": ' * 3000, "9" * 310 + ".5"]


@FUZZ
@given(st.data())
def test_fuzz_demo(tmp_path_factory, data):
    """A demo file (btc learn --demo, btc play --record): a DemoError naming its line, or a
    demo (issue 21: a line nested 3,000 deep, a 310-digit number were internal errors)."""
    from btc.stdlib.platformer.demo import load_demo

    text = demo_seed(tmp_path_factory.getbasetemp())
    tmp = tmp_path_factory.mktemp("demo")
    for _ in range(data.draw(st.integers(1, 4))):
        where = data.draw(st.integers(0, len(text) - 1))
        piece = data.draw(st.sampled_from(DEMO_PIECES))
        cut = data.draw(st.integers(0, 8))
        text = text[:where] + piece + text[where + cut :]
    path = tmp / "fuzz.jsonl"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        load_demo(path)
    except BTError as e:
        assert len(e.render()) < 5_000
        assert e.filename == str(path)


def test_the_checkpoint_seed_loads(tmp_path):
    path = tmp_path / "c.ckpt"
    path.write_text(checkpoint_seed(tmp_path))
    settings_, entries, elapsed = checkpoint.load(path)
    assert len(entries) == 2 and elapsed == 1.5
    assert json.loads(path.read_text())["format"] == checkpoint.FORMAT


@pytest.mark.slow
@LONG
@given(mutated(BT_SEEDS + json_seeds()))
def test_fuzz_long_profile(text):
    _bt_target(text)
    try:
        from_json(text)
    except BTError:
        pass


XML_PIECES = [
    "<", ">", "/>", "</", '"', "'", "&", "&#10;", "&lt;", "<!DOCTYPE x [<!ENTITY a 'b'>]>",
    "<!--", "-->", '<SubTree ID="x"/>', 'ID=""', '_skipIf="', "{key}", "{=}",
    ' num_attempts="-1"', '<include path="/dev/zero"/>', "<Sequence>", "</Sequence>",
    '<BehaviorTree ID="a b">', "\u00e9", "\x00", "9" * 5000, "nan", "&#xD800;", "&#55296;",
]  # fmt: skip


def xml_seeds() -> list[str]:
    seeds = [p.read_text() for p in sorted((ROOT / "tests" / "render" / "xml").glob("*.xml"))]
    return seeds + [(ROOT / "examples" / "nav.xml").read_text()]


@st.composite
def mutated_xml(draw) -> str:
    text = draw(st.sampled_from(xml_seeds()))
    for _ in range(draw(st.integers(1, 6))):
        where = draw(st.integers(0, max(0, len(text) - 1)))
        piece = draw(st.sampled_from(XML_PIECES + PIECES))
        if draw(st.booleans()):
            text = text[:where] + piece + text[where:]
        else:
            text = text[:where] + text[where + draw(st.integers(1, 12)) :]
    return text


@FUZZ
@given(mutated_xml())
def test_fuzz_xml(tmp_path_factory, text):
    """BehaviorTree.CPP XML: a BTError or a module whose .bt text parses back to it."""
    from btc.convert.xml import from_xml

    folder = tmp_path_factory.mktemp("xml")
    try:
        module = from_xml(text, str(folder / "fuzz.xml"))
    except BTError as e:
        assert len(e.render()) < 5_000
        return
    if module.trees:
        source = btc.format(module)
        assert parse(source).trees == module.trees
