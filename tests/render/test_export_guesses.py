"""Export never loses silently (issue 24): a leaf's kind or port names that XML export has to
guess (no vocabulary, no ``# xml`` directive) is reported, by ``to_xml``'s ``guessed`` and by
``btc convert`` / ``btc stats`` (a warning, an error under ``--strict``)."""

from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from btc.cli import main
from btc.convert import converted, load
from btc.convert.xml import Guess, to_xml
from btc.parser import parse
from btc.settings import find_settings

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_FILES = sorted(EXAMPLES.rglob("*.bt"))

BOT = """import robot

tree main:
    fallback:
        battery_low
        sequence:
            find_spot({spot})
            holding("box")
            park({spot})
"""
BOT_PY = """
import btc

vocab = btc.Vocabulary("robot")


@vocab.condition
def battery_low(ctx) -> bool:
    return False


@vocab.condition
def holding(ctx, item: str) -> bool:
    return True


@vocab.action
def find_spot(ctx, spot: btc.Output[str]) -> btc.Status:
    spot.set("a")
    return btc.SUCCESS


@vocab.action
def park(ctx, spot: str) -> btc.Status:
    return btc.SUCCESS
"""


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def guesses_of(module, vocabularies=(), base=None) -> dict[str, Guess]:
    found: list[Guess] = []
    to_xml(module, vocabularies, base_path=base, guessed=found.append)
    return {g.name: g for g in found}


def node_models(text: str) -> dict[str, tuple]:
    """Each node type TreeNodesModel declares: its kind and its ports (direction, name)."""
    model = ET.fromstring(text).find("TreeNodesModel")
    assert model is not None
    return {e.get("ID"): (e.tag, tuple((p.tag, p.get("name")) for p in e)) for e in model}


@pytest.fixture
def bot(tmp_path):
    (tmp_path / "bot.bt").write_text(BOT)
    (tmp_path / "bot.py").write_text(BOT_PY)
    return tmp_path


def test_a_leaf_of_no_vocabulary_is_reported_with_its_position_and_guessed_kind(bot):
    guesses = guesses_of(load(bot / "bot.bt"))
    battery = guesses["battery_low"]
    assert (battery.kind, battery.ports, battery.line, battery.column) == ("action", (), 5, 9)
    assert guesses["holding"].ports == ("arg0",)


def test_every_use_is_counted_and_the_first_is_named(bot):
    (bot / "bot.bt").write_text("tree main: sequence(go(1), go(2), go(3))\n")
    go = guesses_of(load(bot / "bot.bt"))["go"]
    assert (go.uses, go.line, go.column) == (3, 1, 21)


def test_with_the_vocabulary_nothing_is_guessed(bot, capsys):
    code, _, err = run(capsys, "convert", str(bot / "bot.bt"), "-o", str(bot / "bot.xml"),
                       "--vocab", f"{bot / 'bot.py'}:vocab")  # fmt: skip
    assert (code, err) == (0, "")
    models = node_models((bot / "bot.xml").read_text())
    assert models["holding"] == ("Condition", (("input_port", "item"),))
    assert models["find_spot"] == ("Action", (("output_port", "spot"),))


def test_directives_say_what_a_leaf_is_without_a_vocabulary(bot):
    text = "# xml holding: condition(item)\n# xml battery_low: condition()\n" + BOT
    guesses = guesses_of(parse(text, filename="bot.bt"))
    assert set(guesses) == {"find_spot", "park"}


def test_a_directive_with_too_few_ports_still_reports_the_made_up_one(bot):
    guesses = guesses_of(parse("# xml go: action(a)\ntree main: go(1, 2)\n", filename="x.bt"))
    assert (guesses["go"].kind, guesses["go"].ports) == (None, ("arg1",))


def test_an_unknown_decorator_with_arguments_reports_its_ports(bot):
    guesses = guesses_of(parse("tree main: cooldown(3) jump\n", filename="x.bt"))
    assert (guesses["cooldown"].what, guesses["cooldown"].ports) == ("decorator", ("arg0",))


def test_a_leaf_of_an_imported_file_is_named_in_its_own_file(tmp_path):
    (tmp_path / "lib.bt").write_text("tree helper: sequence(look, step(1))\n")
    (tmp_path / "main.bt").write_text('import "lib.bt"\n\ntree main: helper\n')
    guesses = guesses_of(load(tmp_path / "main.bt"))
    assert {g.file for g in guesses.values()} == {str(tmp_path / "lib.bt")}


def test_convert_warns_for_each_guess_and_still_writes(bot, capsys):
    code, _, err = run(capsys, "convert", str(bot / "bot.bt"), "-o", str(bot / "bot.xml"))
    assert code == 0 and (bot / "bot.xml").exists()
    assert f"{bot / 'bot.bt'}:5:9: warning: 'battery_low' is in no vocabulary" in err
    assert "made-up ports arg0" in err
    assert err.count(": warning: ") == 4
    assert "4 node types guessed (it imports robot, a vocabulary btc was not given)" in err


def test_convert_strict_makes_a_guess_an_error_and_writes_nothing(bot, capsys):
    code, _, err = run(
        capsys, "convert", "--strict", str(bot / "bot.bt"), "-o", str(bot / "bot.xml")
    )
    assert code == 1 and not (bot / "bot.xml").exists()
    assert err.count(": error: ") == 4


def test_convert_strict_with_several_inputs_writes_the_others(bot, capsys):
    (bot / "ok.bt").write_text("import platformer\n\ntree main: fallback(enemy(1, 0), right)\n")
    code, _, err = run(capsys, "convert", "--strict", str(bot), "-o", str(bot / "out") + "/",
                       "--to", "xml")  # fmt: skip
    assert code == 1
    assert (bot / "out" / "ok.xml").exists() and not (bot / "out" / "bot.xml").exists()
    assert err.splitlines()[-1].endswith("1 file converted to " + str(bot / "out") + "/, 1 not"
                                         " written (guessed leaves, --strict)")  # fmt: skip


def test_stats_counts_a_leaf_of_no_vocabulary_as_unknown_and_says_so(bot, capsys):
    code, out, err = run(capsys, "stats", str(bot / "bot.bt"))
    assert code == 0
    assert re.search(r"^  unknown +4$", out, re.M) and not re.search(r"^  action ", out, re.M)
    assert f"{bot / 'bot.bt'}:5:9: warning: 'battery_low' is in no vocabulary" in err


def test_stats_with_the_vocabulary_counts_conditions_as_conditions(bot, capsys):
    code, out, err = run(capsys, "stats", str(bot / "bot.bt"), "--vocab",
                         f"{bot / 'bot.py'}:vocab")  # fmt: skip
    assert (code, err) == (0, "")
    assert re.search(r"^  condition +2$", out, re.M) and re.search(r"^  action +2$", out, re.M)


def test_stats_strict_makes_unknown_leaves_an_error(bot, capsys):
    code, out, err = run(capsys, "stats", "--strict", str(bot / "bot.bt"))
    assert code == 1 and out and err.count(": error: ") == 4


# -- every example, and a copy of each without its vocabularies --------------------------------


def _reference(path: Path) -> tuple[str, dict[str, Guess]]:
    """The XML of an example with its vocabularies (those its project settings name)."""
    found: list[Guess] = []
    module = load(path)
    vocabularies = find_settings(path).vocabularies()
    text = converted(module, "xml", vocabularies, base_path=path.parent, guessed=found.append)
    return text, {g.name: g for g in found}


@pytest.fixture(scope="module")
def bare_examples(tmp_path_factory) -> Path:
    """A copy of examples/ without settings and without any ``import VOCABULARY`` line."""
    root = tmp_path_factory.mktemp("bare") / "examples"
    shutil.copytree(EXAMPLES, root, ignore=shutil.ignore_patterns("*.toml", "*.py"))
    for path in root.rglob("*.bt"):
        lines = path.read_text().splitlines(keepends=True)
        kept = [line for line in lines if not re.match(r"import [A-Za-z_]", line)]
        path.write_text("".join(kept))
    return root


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: str(p.relative_to(EXAMPLES)))
def test_every_example_exports_without_a_guess_with_its_settings(path):
    assert _reference(path)[1] == {}


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: str(p.relative_to(EXAMPLES)))
def test_every_difference_a_missing_vocabulary_makes_is_reported(path, bare_examples):
    """0 silent losses: each node type whose kind or ports differ from the export with the
    vocabularies is one ``guessed`` names."""
    reference, _ = _reference(path)
    copy = bare_examples / path.relative_to(EXAMPLES)
    found: list[Guess] = []
    text = converted(load(copy), "xml", (), base_path=copy.parent, guessed=found.append)
    guessed = {g.name for g in found}
    want, got = node_models(reference), node_models(text)
    changed = {name for name in want.keys() | got.keys() if want.get(name) != got.get(name)}
    assert changed <= guessed, f"lost silently: {sorted(changed - guessed)}"
    assert all(name in got for name in guessed)  # nothing is reported that was not written


def test_a_node_type_of_behaviortree_cpp_itself_is_no_guess():
    guesses = guesses_of(parse("tree main: sequence(AlwaysSuccess, ScriptCondition)\n"))
    assert guesses == {}


def test_a_leaf_of_a_vocabulary_an_imported_file_imports_keeps_its_port_names(tmp_path):
    (tmp_path / "lib.bt").write_text("import platformer\n\ntree look: enemy(1, 0)\n")
    (tmp_path / "main.bt").write_text('import "lib.bt"\n\ntree main: fallback(look, enemy(2, 0))\n')
    found: list[Guess] = []
    text = to_xml(load(tmp_path / "main.bt"), guessed=found.append)
    assert found == []
    assert '<enemy dx="2" dy="0"/>' in text
    assert node_models(text)["enemy"] == ("Condition", (("input_port", "dx"), ("input_port", "dy")))
