"""A corpus of user inputs that were "internal error"s (issue 21, item 4), run through the CLI:
each is now a clear error naming its file (and line:col where it has one), exit 2, or works.

Lone surrogates (``"\\ud800"`` in a ``.bt`` string, a JSON or YAML string), JSON nested
thousands deep (``json.loads`` recursion), integers too large for a float or of over 4,300
digits (Python's int-string limit).  Standard streams that cannot be written are in
tests/test_standard_streams.py, demo files in tests/platformer/test_play.py."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from btc.cli import main

ROOT = Path(__file__).resolve().parents[2]
MAP = ROOT / "examples" / "maps" / "testbed1.txt"

SURROGATE_BT = (
    'import platformer\ntree main:\n    sequence:\n        say("\\ud800")\n        right\n'
)
PLAIN_BT = "import platformer\ntree main: right\n"
DEEP = "[" * 3000 + "]" * 3000
HUGE = "9" * 5000  # over Python's 4,300-digit limit for int(str)


def run(capsys, tmp_path, monkeypatch, files: dict[str, str], argv: list[str]):
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    code = main(argv)
    out, err = capsys.readouterr()
    assert "internal error" not in err and "Traceback" not in err, err
    return code, out, err


# (label, files, argv, how the message starts, words it must contain)
CORPUS = [
    *[
        (
            f"surrogate escape in .bt, {' '.join(argv)}",
            {"s.bt": SURROGATE_BT},
            argv,
            "s.bt:4:14: error: ",
            "lone surrogate",
        )
        for argv in (
            ["convert", "s.bt", "-o", "s.json"],
            ["convert", "s.bt", "-o", "s.xml"],
            ["check", "s.bt"],
            ["fmt", "s.bt"],
            ["stats", "s.bt"],
            ["render", "s.bt", "-o", "s.dot"],
        )
    ],
    (
        "surrogate escape in a JSON tree",
        {
            "s.json": '{"format": "btc", "trees": [{"name": "t", "root": '
            '{"type": "leaf", "name": "say", "args": ["\\ud800"]}}]}'
        },
        ["convert", "s.json", "-o", "s.bt"],
        "s.json: error: ",
        "lone surrogate",
    ),
    (
        "surrogate character reference in XML",
        {
            "s.xml": '<root BTCPP_format="4"><BehaviorTree ID="t">'
            '<Action ID="say" text="&#xD800;"/></BehaviorTree></root>'
        },
        ["convert", "s.xml", "-o", "s.bt"],
        "s.xml:1:",
        "invalid character",
    ),
    (
        "surrogate in a level's map path",
        {"a.bt": PLAIN_BT, "l.yaml": 'map: "\\ud800.txt"\n'},
        ["run", "a.bt", "l.yaml"],
        "l.yaml:1:6: error: ",
        "lone surrogate",
    ),
    (
        "float literal beyond a double in .bt",
        {"f.bt": "tree t: say(1e400)\n"},
        ["check", "f.bt"],
        "f.bt:1:13: error: ",
        "too large for a float",
    ),
    (
        "highlight file nested 3,000 deep",
        {"a.bt": PLAIN_BT, "h.json": DEEP + "\n"},
        ["render", "a.bt", "--highlight", "h.json", "-o", "a.dot"],
        "h.json:1: error: ",
        "JSON object",
    ),
    (
        "highlight trace nested 3,000 deep",
        {"a.bt": PLAIN_BT, "h.json": '{"trace": ' + DEEP + "}\n"},
        ["render", "a.bt", "--highlight", "h.json", "-o", "a.dot"],
        "h.json: error: ",
        "each tick must be an object",
    ),
    (
        "highlight file with a 5,000-digit integer",
        {"a.bt": PLAIN_BT, "h.json": '{"trace": [' + HUGE + "]}\n"},
        ["render", "a.bt", "--highlight", "h.json", "-o", "a.dot"],
        "h.json:1:12: error: ",
        "over 4,300 digits",
    ),
    (
        "highlight line with a 5,000-digit integer",
        {"a.bt": PLAIN_BT, "h.json": '{"nodes": {}}\n{"tick": ' + HUGE + "}\n"},
        ["render", "a.bt", "--highlight", "h.json", "-o", "a.dot"],
        "h.json:2:10: error: ",
        "over 4,300 digits",
    ),
    (
        "learning log line nested 3,000 deep",
        {"l.log": '{"episodes": 1, "best": ' + DEEP + ', "mean": 0.5}\n'},
        ["plot", "l.log", "-o", "l.png"],
        "l.log:1: error: ",
        "'best'",
    ),
    (
        "learning log with a 5,000-digit integer",
        {"l.log": '{"episodes": ' + HUGE + ', "best": 0.5, "mean": 0.5}\n'},
        ["plot", "l.log", "-o", "l.png"],
        "l.log:1:14: error: ",
        "over 4,300 digits",
    ),
]


#: The cases that are syntax errors ``btc check`` finds: a problem found, exit 1 (issue 24,
#: docs/cli.md's table); every other verb cannot run on them, exit 2.
FOUND_BY_CHECK = {"surrogate escape in .bt, check s.bt", "float literal beyond a double in .bt"}


@pytest.mark.parametrize(
    ("label", "files", "argv", "head", "words"), CORPUS, ids=[c[0] for c in CORPUS]
)
def test_a_hostile_input_is_a_clear_error(
    capsys, tmp_path, monkeypatch, label, files, argv, head, words
):
    code, _, err = run(capsys, tmp_path, monkeypatch, files, argv)
    assert code == (1 if label in FOUND_BY_CHECK else 2), err
    assert err.startswith(head) and words in err, err


@pytest.mark.parametrize(
    "count", ["99999999999999999999", "9" * 400], ids=["20 digits", "400 digits"]
)
def test_a_huge_repeat_count_checks_and_runs(capsys, tmp_path, monkeypatch, count):
    files = {"r.bt": f"import platformer\ntree main: repeat({count}) right\n"}
    argv = ["run", "r.bt", str(MAP), "--max-ticks", "3"]
    code, out, err = run(capsys, tmp_path, monkeypatch, files, argv)
    assert code == 0, err
    assert "stopped at --max-ticks after 3 ticks" in out


def test_a_surrogate_pair_escape_converts_to_json_as_its_character(capsys, tmp_path, monkeypatch):
    files = {"p.bt": 'import platformer\ntree main: sequence(say("\\ud83d\\ude00"), right)\n'}
    code, _, err = run(capsys, tmp_path, monkeypatch, files, ["convert", "p.bt", "-o", "p.json"])
    assert code == 0, err
    assert '"\U0001f600"' in (tmp_path / "p.json").read_text(encoding="utf-8")


def test_learn_into_a_folder_named_with_an_undecodable_byte_writes_its_command_escaped(
    capsys, tmp_path, monkeypatch
):
    # the folder's \xff byte is the lone surrogate \udcff in Python: the header comment holding
    # the command line could not be encoded to UTF-8
    folder = tmp_path / os.fsdecode(b"d\xff")
    folder.mkdir()
    level = str(ROOT / "examples" / "testbed1.yaml")
    out = os.path.join(os.fsdecode(b"d\xff"), "l.bt")
    argv = ["learn", level, "-o", out, "--budget", "5", "--workers", "1", "-q"]
    code, _, err = run(capsys, tmp_path, monkeypatch, {}, argv)
    assert code in (0, 1), err
    text = (folder / "l.bt").read_text(encoding="utf-8")
    assert "-o 'd\\udcff/l.bt'" in text
