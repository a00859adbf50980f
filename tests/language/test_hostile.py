"""Hostile and careless inputs (issue 13): each finding with its smallest reproducer.

Every user mistake is a BTError (exit 2, no "internal error"), every input's cost is bounded,
and an output write keeps the identity of the user's file (symlink, mode, hard links)."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from btc.cli import main

FORMATTED = "tree main: right\n"
UNFORMATTED = "tree   main:   right\n"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_user_error(code, err):
    assert code == 2, err
    assert "internal error" not in err and "Traceback" not in err


# -- file identity of outputs ------------------------------------------------------------------


def test_fmt_in_place_follows_a_symlink_and_keeps_it(capsys, tmp_path):
    real = tmp_path / "real.bt"
    real.write_text(UNFORMATTED)
    link = tmp_path / "link.bt"
    link.symlink_to(real.name)
    code, _, err = run(capsys, "fmt", "-i", str(link))
    assert code == 0, err
    assert link.is_symlink() and os.readlink(link) == real.name
    assert real.read_text() == FORMATTED


@pytest.mark.parametrize("mode", [0o600, 0o755, 0o640])
def test_fmt_in_place_keeps_the_mode(capsys, tmp_path, mode):
    path = tmp_path / "a.bt"
    path.write_text(UNFORMATTED)
    path.chmod(mode)
    code, _, err = run(capsys, "fmt", "-i", str(path))
    assert code == 0, err
    assert path.read_text() == FORMATTED
    assert stat.S_IMODE(path.stat().st_mode) == mode


def test_a_read_only_file_is_not_rewritten(capsys, tmp_path):
    path = tmp_path / "a.bt"
    path.write_text(UNFORMATTED)
    path.chmod(0o444)
    code, _, err = run(capsys, "fmt", "-i", str(path))
    assert_user_error(code, err)
    assert "read-only" in err
    assert path.read_text() == UNFORMATTED


def test_a_hard_linked_file_is_refused_and_the_links_stay(capsys, tmp_path):
    path = tmp_path / "a.bt"
    path.write_text(UNFORMATTED)
    other = tmp_path / "b.bt"
    os.link(path, other)
    code, _, err = run(capsys, "fmt", "-i", str(path))
    assert_user_error(code, err)
    assert "hard links" in err
    assert os.path.samefile(path, other) and path.read_text() == UNFORMATTED


def test_fmt_in_place_goes_on_after_an_unwritable_file(capsys, tmp_path):
    files = [tmp_path / f"{n}.bt" for n in "abc"]
    for f in files:
        f.write_text(UNFORMATTED)
    files[0].chmod(0o444)
    code, _, err = run(capsys, "fmt", "-i", *map(str, files))
    assert_user_error(code, err)
    assert files[1].read_text() == FORMATTED and files[2].read_text() == FORMATTED


def test_a_temporary_file_of_a_killed_writer_is_removed(capsys, tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        text=True,
        capture_output=True,
        check=True,
    )
    pid = int(dead.stdout)
    stale = tmp_path / f".out.json.{pid}.abc123.tmp"
    stale.write_text("half")
    src = tmp_path / "a.bt"
    src.write_text(FORMATTED)
    code, _, err = run(capsys, "convert", str(src), "-o", str(tmp_path / "out.json"))
    assert code == 0, err
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bt", "out.json"]


@pytest.mark.parametrize(
    "argv",
    [
        ["convert", "{src}", "-o", "{missing}/out.json"],
        ["render", "{src}", "-o", "{missing}/out.dot"],
        ["convert", "{src}", "-o", "{folder}"],
    ],
)
def test_bad_output_paths_are_user_errors(capsys, tmp_path, argv):
    src = tmp_path / "a.bt"
    src.write_text(FORMATTED)
    (tmp_path / "out.xml").mkdir()
    values = {"src": src, "missing": tmp_path / "nope", "folder": tmp_path / "out.xml"}
    code, _, err = run(capsys, *[a.format(**values) for a in argv])
    assert_user_error(code, err)


def test_write_errors_are_user_errors(capsys, tmp_path):
    # A write under /proc fails with an OS error that must not be "internal".
    src = tmp_path / "a.bt"
    src.write_text(FORMATTED)
    code, _, err = run(capsys, "convert", str(src), "-o", "/proc/self/nope.json")
    assert_user_error(code, err)


# -- inputs ------------------------------------------------------------------------------------


def test_a_fifo_is_refused_without_waiting(capsys, tmp_path):
    fifo = tmp_path / "a.bt"
    os.mkfifo(fifo)
    code, _, err = run(capsys, "check", str(fifo))
    assert_user_error(code, err)
    assert "FIFO" in err


def test_a_device_map_is_refused(capsys, tmp_path):
    level = tmp_path / "l.yaml"
    level.write_text("map: /dev/zero\n")
    tree = tmp_path / "t.bt"
    tree.write_text("import platformer\ntree main: right\n")
    code, _, err = run(capsys, "run", str(tree), str(level))
    assert_user_error(code, err)
    assert "device" in err


def test_check_exits_2_on_a_malformed_file(capsys, tmp_path):
    path = tmp_path / "bad.bt"
    path.write_text("tree main: sequence(\n")
    code, _, err = run(capsys, "check", str(path))
    assert_user_error(code, err)


def test_error_messages_are_bounded(capsys, tmp_path):
    path = tmp_path / "a.bt"
    path.write_text("import platformer\ntree main: " + "x" * 200_000 + "\n")
    code, _, err = run(capsys, "check", str(path))
    assert code in (1, 2)
    assert len(err) < 5_000


def test_nul_in_an_import_is_a_user_error(capsys, tmp_path):
    path = tmp_path / "a.bt"
    path.write_text('import "\\u0000.bt"\ntree main: right\n')
    code, _, err = run(capsys, "check", str(path))
    assert code in (1, 2), err
    assert "internal error" not in err


# -- YAML levels -------------------------------------------------------------------------------

MAP = """map_text: |
  ----------
  M--------F
  XXXXXXXXXX
"""


def billion_laughs(levels: int = 9) -> str:
    """``mario.mode`` as 9 levels of lists of 9 aliases of the level below: 9^9 leaves."""
    parts = ["&a1 [" + ", ".join(["x"] * 9) + "]"]
    for i in range(2, levels + 1):
        parts.append(f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return MAP + "mario:\n  mode: [" + ", ".join(parts) + "]\n"


def yaml_run(capsys, tmp_path, text):
    level = tmp_path / "l.yaml"
    level.write_text(text)
    tree = tmp_path / "t.bt"
    tree.write_text("import platformer\ntree main: right\n")
    return run(capsys, "run", str(tree), str(level), "--max-ticks", "1")


def test_nested_aliases_are_not_expanded(capsys, tmp_path):
    # 9 levels of self-similar lists: 9^9 elements if constructed and printed.
    text = billion_laughs()
    assert len(text) < 600
    code, _, err = yaml_run(capsys, tmp_path, text)
    assert_user_error(code, err)
    assert "a list" in err and len(err) < 2_000


@pytest.mark.parametrize(
    "value",
    ["!!python/object/apply:os.system ['true']", '!!int "abc"', "!unknown 3", "!!float x"],
)
def test_bad_tags_are_level_errors(capsys, tmp_path, value):
    text = MAP + f"time_limit: {value}\n"
    code, _, err = yaml_run(capsys, tmp_path, text)
    assert_user_error(code, err)
    assert "l.yaml:" in err


def test_control_characters_and_deep_nesting_are_level_errors(capsys, tmp_path):
    code, _, err = yaml_run(capsys, tmp_path, "name: a\x07b\nmap_text: x\n")
    assert_user_error(code, err)
    code, _, err = yaml_run(capsys, tmp_path, "name: " + "[" * 5000 + "]" * 5000 + "\n")
    assert_user_error(code, err)


# -- converters --------------------------------------------------------------------------------


def test_an_empty_json_does_not_replace_a_bt_file(capsys, tmp_path):
    src = tmp_path / "in.json"
    src.write_text('{"format":"btc","trees":[]}')
    out = tmp_path / "out.bt"
    out.write_text(FORMATTED)
    code, _, err = run(capsys, "convert", str(src), "-o", str(out))
    assert_user_error(code, err)
    assert out.read_text() == FORMATTED
