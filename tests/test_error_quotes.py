"""What error messages may quote (issue 21, item 1; docs/cli.md, "What error messages quote").

A file reached by reference (a level's ``map:``, a ``.bt`` import, a checkpoint's levels, a
demo's ``level.path``, an XML ``<include>``) that lies outside the folder tree it was reached
from, or under /proc, is still named with its line and column, but no line of it is printed and
the message quotes nothing of it.  The same file inside the tree is quoted as before.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from btc.cli import main
from btc.files import quote_refusal

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SECRET = "SECRET_TOKEN=hunter2-not-for-logs"
PASSWD = "root:x:0:0:SECRETHASH:/root:/bin/bash\n"
SMALL_LEVEL = """\
name: small
generate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1500
"""

needs_proc = pytest.mark.skipif(
    not os.path.exists("/proc/self/environ"), reason="needs Linux /proc"
)


def btc(*args: str, cwd: Path) -> tuple[int, str]:
    """Run btc in a child whose environment holds SECRET; (exit code, stdout + stderr)."""
    # first in the environment: an excerpt of /proc/self/environ would start with it
    env = {"SECRET_TOKEN": SECRET.split("=", 1)[1], **os.environ}
    done = subprocess.run(
        [sys.executable, "-m", "btc", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return done.returncode, done.stdout + done.stderr


@pytest.fixture
def tree(tmp_path):
    """A project folder, and next to it (outside it) a file that looks like /etc/passwd."""
    project = tmp_path / "project"
    project.mkdir()
    (tmp_path / "passwd").write_text(PASSWD)
    return project


# -- the rule ----------------------------------------------------------------------------------


def test_a_file_inside_the_tree_of_its_kind_may_be_quoted(tree):
    (tree / "maps").mkdir()
    (tree / "maps" / "a.txt").write_text("-\n")
    assert quote_refusal(tree / "maps" / "a.txt", within=tree, kinds=(".txt",)) is None


def test_a_file_reached_through_dotdot_out_of_the_tree_may_not_be_quoted(tree):
    reason = quote_refusal(tree / ".." / "passwd", within=tree)
    assert reason is not None and "outside" in reason


def test_a_symlink_out_of_the_tree_may_not_be_quoted(tree):
    (tree / "link.txt").symlink_to(tree.parent / "passwd")
    assert quote_refusal(tree / "link.txt", within=tree) is not None


def test_a_named_symlink_out_of_its_folder_may_not_be_quoted(tree):
    (tree / "link.bt").symlink_to(tree.parent / "passwd")
    assert "symlink" in quote_refusal(tree / "link.bt")


@needs_proc
def test_a_file_under_proc_is_never_quoted_even_when_named():
    assert "/proc" in quote_refusal("/proc/self/environ", within="/proc")


def test_a_referenced_file_of_another_kind_may_not_be_quoted(tree):
    (tree / ".env").write_text(SECRET + "\n")
    assert "not a .txt file" in quote_refusal(tree / ".env", within=tree, kinds=(".txt",))


# -- level map: --------------------------------------------------------------------------------


@needs_proc
def test_a_level_map_in_proc_quotes_nothing_of_the_environment(tree):
    (tree / "level.yaml").write_text("map: /proc/self/environ\n")
    code, out = btc("play", "level.yaml", cwd=tree)
    assert code == 2
    assert "/proc/self/environ" in out
    assert "hunter2" not in out


def test_a_level_map_out_of_the_tree_is_named_at_its_position_without_its_text(tree):
    (tree / "level.yaml").write_text("map: ../passwd\n")
    code, out = btc("play", "level.yaml", cwd=tree)
    assert code == 2
    assert "passwd:1:5: error: unknown map character (use '-'" in out and "':'" not in out
    assert "root:x" not in out and "SECRETHASH" not in out


def test_a_level_map_out_of_the_tree_keeps_messages_that_quote_nothing(tree):
    (tree.parent / "m.txt").write_text("-ooooooooX-\nXX\n")
    (tree / "level.yaml").write_text("map: ../m.txt\n")
    code, out = btc("play", "level.yaml", cwd=tree)
    assert code == 2
    assert "m.txt:2:3: error: row 2 has 2 tiles but the first row has 11" in out
    assert "oooo" not in out  # no excerpt


def test_a_bad_level_map_inside_the_tree_is_still_quoted(tree):
    (tree / "level.yaml").write_text("map: map.txt\n")
    (tree / "map.txt").write_text("-~--\nM-F#\n")
    code, out = btc("play", "level.yaml", cwd=tree)
    assert code == 2
    assert "map.txt:1:2: error: unknown map character '~'" in out
    assert "    -~--\n" in out


# -- .bt imports ---------------------------------------------------------------------------------


@needs_proc
def test_a_bt_import_that_is_a_symlink_to_proc_quotes_nothing(tree):
    (tree / "env.bt").symlink_to("/proc/self/environ")
    (tree / "main.bt").write_text('import platformer\nimport "env.bt"\ntree main: right\n')
    level = str(EXAMPLES / "testbed1.yaml")
    code, out = btc("run", "main.bt", level, cwd=tree)
    assert code == 2
    assert "env.bt:1:" in out and "not valid .bt source" in out
    assert "hunter2" not in out


def test_a_bt_import_symlinked_out_of_the_tree_quotes_nothing(tree):
    (tree / "lib.bt").symlink_to(tree.parent / "passwd")
    (tree / "main.bt").write_text('import platformer\nimport "lib.bt"\ntree main: right\n')
    code, out = btc("check", "main.bt", cwd=tree)
    assert code == 1  # btc check: checked and found problems
    assert "lib.bt:1:1: error: not valid .bt source" in out
    assert "root:x" not in out and "SECRETHASH" not in out


def test_a_check_error_in_an_import_out_of_the_tree_quotes_no_name_of_it(tree):
    (tree.parent / "lib.bt").write_text("tree helper: secret_word_here\n")
    (tree / "main.bt").write_text('import platformer\nimport "../lib.bt"\ntree main: helper\n')
    code, out = btc("check", "main.bt", cwd=tree)
    assert code == 1
    assert "lib.bt:1:14: error: the imported file has an error here" in out
    assert "secret_word_here" not in out


def test_an_error_in_an_import_inside_the_tree_is_still_quoted(tree):
    (tree / "lib.bt").write_text("tree helper: jupm\n")
    (tree / "main.bt").write_text('import platformer\nimport "lib.bt"\ntree main: helper\n')
    code, out = btc("check", "main.bt", cwd=tree)
    assert code == 1
    assert "unknown action or condition 'jupm'" in out and "    tree helper: jupm\n" in out


def test_a_named_bt_symlink_out_of_its_folder_quotes_nothing(tree):
    # `btc check *.bt` in a cloned repository: the glob names the link, not its target
    (tree / "x.bt").symlink_to(tree.parent / "passwd")
    code, out = btc("check", "x.bt", cwd=tree)
    assert code == 1  # a syntax error: a problem found (issue 24)
    assert "x.bt:1:1: error: not valid .bt source" in out
    assert "root:x" not in out


# -- checkpoint settings.levels ------------------------------------------------------------------


def _checkpoint_naming(tree: Path, level: str) -> Path:
    (tree / "small.yaml").write_text(SMALL_LEVEL)
    ckpt = tree / "run.ckpt"
    args = ["learn", "-q", str(tree / "small.yaml"), "-o", str(tree / "o.bt")]
    assert main([*args, "--workers", "1", "--budget", "50", "--checkpoint", str(ckpt)]) == 0
    data = json.loads(ckpt.read_text())
    data["settings"]["levels"] = [level]
    ckpt.write_text(json.dumps(data))
    return ckpt


def test_a_checkpoint_level_out_of_its_folder_quotes_nothing(tree):
    ckpt = _checkpoint_naming(tree, str(tree.parent / "passwd"))
    code, out = btc("learn", "-q", "--resume", str(ckpt), "-o", "o2.bt", "--budget", "50", cwd=tree)
    assert code == 2
    assert "passwd:1:5: error: unknown map character (use '-'" in out and "':'" not in out
    assert "root:x" not in out and "SECRETHASH" not in out


@needs_proc
def test_a_checkpoint_level_in_proc_quotes_nothing(tree):
    ckpt = _checkpoint_naming(tree, "/proc/self/environ")
    code, out = btc("learn", "-q", "--resume", str(ckpt), "-o", "o2.bt", "--budget", "50", cwd=tree)
    assert code == 2
    assert "/proc/self/environ" in out
    assert "hunter2" not in out


# -- demo level.path -----------------------------------------------------------------------------


def test_a_demo_level_path_with_dotdot_quotes_nothing(tree):
    (tree / "small.yaml").write_text(SMALL_LEVEL)
    demo = tree / "demo.jsonl"
    args = ["play", str(tree / "small.yaml"), "--agent", "keys:R*30", "--record", str(demo)]
    assert main(args) == 0
    lines = demo.read_text().split("\n")
    header = json.loads(lines[0])
    header["level"]["path"] = "../../../../../../../../" + str(tree.parent / "passwd")
    lines[0] = json.dumps(header)
    demo.write_text("\n".join(lines))
    code, out = btc("learn", "-q", "--demo", "demo.jsonl", "-o", "o.bt", cwd=tree)
    assert code == 2
    assert "passwd:1:5: error: unknown map character (use '-'" in out and "':'" not in out
    assert "root:x" not in out and "SECRETHASH" not in out


# -- XML <include> -------------------------------------------------------------------------------

XML_MAIN = """\
<root BTCPP_format="4" main_tree_to_execute="M">
  <include path="{path}"/>
  <BehaviorTree ID="M"><SubTree ID="Other"/></BehaviorTree>
</root>
"""
XML_BAD_INCLUDED = """\
<root BTCPP_format="4">
  <BehaviorTree ID="Other"><AlwaysSuccess/></BehaviorTree>
  <Secret_word_here/>
</root>
"""


def test_an_xml_include_out_of_the_tree_quotes_nothing_of_it(tree):
    (tree.parent / "other.xml").write_text(XML_BAD_INCLUDED)
    (tree / "main.xml").write_text(XML_MAIN.format(path="../other.xml"))
    code, out = btc("convert", "main.xml", "-o", "o.bt", cwd=tree)
    assert code == 2
    assert "other.xml:3:3: error:" in out
    assert "Secret_word_here" not in out


def test_an_xml_include_inside_the_tree_is_still_quoted(tree):
    (tree / "other.xml").write_text(XML_BAD_INCLUDED)
    (tree / "main.xml").write_text(XML_MAIN.format(path="other.xml"))
    code, out = btc("convert", "main.xml", "-o", "o.bt", cwd=tree)
    assert code == 2
    assert "unexpected <Secret_word_here>" in out


# -- files named on the command line -------------------------------------------------------------


@needs_proc
def test_a_symlink_to_proc_found_in_a_checked_folder_quotes_nothing(tree):
    (tree / "trees").mkdir()
    (tree / "trees" / "env.bt").symlink_to("/proc/self/environ")
    code, out = btc("check", "trees", cwd=tree)
    assert code == 1  # a syntax error: a problem found (issue 24)
    assert "env.bt:1:" in out and "not valid .bt source" in out
    assert "hunter2" not in out


def test_a_named_json_symlink_out_of_its_folder_quotes_no_value_or_key_of_it(tree):
    (tree.parent / "t.json").write_text(
        '{"format": "btc", "version": 1, "imports": [], "trees": '
        '[{"name": "SECRET-WORD", "root": {"type": "leaf", "name": "x"}}]}'
    )
    (tree / "t.json").symlink_to(tree.parent / "t.json")
    code, out = btc("convert", "t.json", "-o", "o.bt", cwd=tree)
    assert code == 2
    assert "t.json: error: not a valid JSON tree file" in out
    assert "SECRET-WORD" not in out and "trees[0]" not in out


def test_a_named_xml_symlink_out_of_its_folder_quotes_nothing(tree):
    (tree.parent / "other.xml").write_text(XML_BAD_INCLUDED)
    (tree / "t.xml").symlink_to(tree.parent / "other.xml")
    code, out = btc("convert", "t.xml", "-o", "o.bt", cwd=tree)
    assert code == 2
    assert "t.xml:3:3: error: not a valid BehaviorTree.CPP XML file" in out
    assert "Secret_word_here" not in out


def test_an_unknown_key_of_a_level_out_of_the_tree_is_not_named(tree):
    (tree.parent / "secret.yaml").write_text("SECRET_KEY_NAME: 1\n")
    (tree / "level.yaml").symlink_to(tree.parent / "secret.yaml")
    code, out = btc("play", "level.yaml", cwd=tree)
    assert code == 2
    assert "level.yaml:1:1: error: not a valid level file" in out
    assert "SECRET_KEY_NAME" not in out


def test_a_checkpoint_demo_out_of_its_folder_quotes_no_value_of_it(tree):
    ckpt = _checkpoint_naming(tree, str(tree / "small.yaml"))
    (tree / "small.yaml").write_text(SMALL_LEVEL)
    demo = tree.parent / "demo.jsonl"
    args = ["play", str(tree / "small.yaml"), "--agent", "keys:R*30", "--record", str(demo)]
    assert main(args) == 0
    lines = demo.read_text().split("\n")
    header = json.loads(lines[0])
    header["mode"] = "SECRET_VALUE"
    lines[0] = json.dumps(header)
    demo.write_text("\n".join(lines))
    data = json.loads(ckpt.read_text())
    data["settings"]["options"]["demo"] = [str(demo)]
    ckpt.write_text(json.dumps(data))
    code, out = btc("learn", "-q", "--resume", str(ckpt), "-o", "o2.bt", "--budget", "50", cwd=tree)
    assert code == 2
    assert "demo.jsonl:1: error: not a valid demo file" in out
    assert "SECRET_VALUE" not in out
