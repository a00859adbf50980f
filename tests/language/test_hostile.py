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


def test_check_reports_a_malformed_file_as_a_problem_exit_1(capsys, tmp_path):
    # issue 24: a syntax error is a problem check found (docs/cli.md's table)
    path = tmp_path / "bad.bt"
    path.write_text("tree main: sequence(\n")
    code, _, err = run(capsys, "check", str(path))
    assert code == 1, err
    assert "internal error" not in err and "Traceback" not in err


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


# -- deep, wide and exponential trees -----------------------------------------------------------


def chain(n: int) -> str:
    lines = ["import platformer"] + [f"tree t{i}: t{i + 1}" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def doubling(n: int, control: str) -> str:
    lines = ["import platformer"]
    lines += [f"tree t{i}: {control}(t{i + 1}, t{i + 1})" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def nested(n: int, opener: str, closer: str = "") -> str:
    return "import platformer\ntree t: " + opener * n + "right" + closer * n + "\n"


class Ctx:
    """The few platformer calls the trees below make: ``press`` (the actions' inline form, in
    generated code) or ``keys |=`` (the actions' functions, which trees past
    compiler.DEEP_TICK levels call)."""

    def __init__(self) -> None:
        self.presses = 0
        self._keys = 0

    def press(self, key) -> object:
        from btc.status import SUCCESS

        self.presses += 1
        return SUCCESS

    @property
    def keys(self) -> int:
        return self._keys

    @keys.setter
    def keys(self, value: int) -> None:
        self.presses += 1
        self._keys = value


def tick(source: str, ctx=None):
    from btc.stdlib.platformer import vocabulary

    import btc

    tree = btc.compile(source, [vocabulary])
    return tree, tree.tick(ctx if ctx is not None else Ctx())


@pytest.mark.parametrize(
    "source",
    [
        chain(300),
        nested(300, "repeat(2) "),
        nested(300, "sequence*(", ")"),
        nested(300, "retry(2) not "),
    ],
    ids=["chain-300", "repeat-300", "sequence*-300", "retry-not-300"],
)
def test_a_few_hundred_levels_compile_and_tick(source):
    from btc.status import RUNNING, SUCCESS

    ctx = Ctx()
    tree, status = tick(source, ctx)
    # repeat(2) over a leaf that succeeds at once is RUNNING until its second success
    assert status in (SUCCESS, RUNNING) and ctx.presses >= 1
    tree.halt(Ctx())


def test_ten_thousand_nested_memory_sequences_tick():
    from btc.status import SUCCESS

    ctx = Ctx()
    tree, status = tick(nested(10_000, "sequence*(", ")"), ctx)
    assert status is SUCCESS and ctx.presses == 1
    assert tree.tick(ctx) is SUCCESS and ctx.presses == 2


def test_a_long_chain_of_references_checks_and_compiles():
    from btc.status import SUCCESS

    _, status = tick(chain(5_000))
    assert status is SUCCESS


def test_exponential_expansion_of_state_is_a_check_error(capsys, tmp_path):
    path = tmp_path / "dup.bt"
    path.write_text(doubling(16, "sequence*"))
    assert len(path.read_bytes()) < 600
    code, _, err = run(capsys, "check", str(path))
    assert code == 1 and "expands to" in err, err
    level = tmp_path / "l.yaml"
    level.write_text(MAP)
    code, _, err = run(capsys, "run", str(path), str(level), "--max-ticks", "2")
    assert code == 2 and "expands to" in err, err


@pytest.mark.parametrize("trace", [False, True])
def test_exponential_sharing_without_state_compiles_once(capsys, tmp_path, trace):
    # 2^14 leaves expanded; each tree is one function, so the code is linear in the source.
    # (Ticking visits every use: 25 levels are refused, tests/language/test_tick_bound.py.)
    import btc

    source = doubling(14, "fallback")
    assert len(source) < 1_000
    tree, status = tick(source)
    from btc.status import SUCCESS

    assert status is SUCCESS and tree.blackboard is not None
    traced = btc.compile(source, trace=trace)
    assert len(traced.source) < 12_000, len(traced.source)
    path = tmp_path / "dup.bt"
    path.write_text(source)
    code, _, err = run(capsys, "check", str(path))
    assert code == 0, err
    level = tmp_path / "l.yaml"
    level.write_text(MAP)
    args = ["run", str(path), str(level), "--max-ticks", "2"] + (["--trace"] if trace else [])
    code, _, err = run(capsys, *args)
    assert code == 0, err


def test_modest_sharing_is_allowed():
    from btc.status import SUCCESS

    _, status = tick(doubling(8, "sequence*"))  # 255 instances of state
    assert status is SUCCESS


@pytest.mark.parametrize("fmt", ["json", "bt"])
def test_ten_thousand_deep_trees_convert_both_ways(tmp_path, fmt, capsys):
    src = tmp_path / "deep.bt"
    src.write_text(nested(10_000, "sequence(", ")"))
    out = tmp_path / "deep.json"
    code, _, err = run(capsys, "convert", str(src), "-o", str(out))
    assert code == 0, err
    back = tmp_path / f"back.{fmt}"
    code, _, err = run(capsys, "convert", str(out), "-o", str(back))
    assert code == 0, err


def test_stats_and_render_of_a_deep_tree_are_linear(tmp_path, capsys):
    src = tmp_path / "deep.bt"
    src.write_text(nested(10_000, "sequence(", ")"))
    code, out, err = run(capsys, "stats", str(src), "--json")
    assert code == 0, err
    import json

    assert json.loads(out)["nodes"] == 10_001
    dot = tmp_path / "deep.dot"
    code, _, err = run(capsys, "render", str(src), "-o", str(dot))
    assert code == 0, err
    # Address ids would make this ~100 MB (the sum of 10,000 depths); numbered ids keep it small.
    assert dot.stat().st_size < 2_000_000


def test_run_trace_of_a_deep_tree_has_short_ids_and_highlights_its_deep_nodes(tmp_path, capsys):
    # Address ids of a 10,000-deep tree added up to 100 MB per tick; past names.MAX_ADDRESS
    # levels a node's id is its preorder number ("t:~N"), so the output is linear in size.
    import json

    from btc import names
    from btc.render import NOT_TICKED, STATUS_COLOURS

    level = tmp_path / "l.yaml"
    level.write_text(MAP)
    sizes = {}
    for depth in (5_000, 10_000):
        src = tmp_path / f"deep{depth}.bt"
        src.write_text(nested(depth, "sequence*(", ")"))
        code, out, err = run(capsys, "run", str(src), str(level), "--max-ticks", "3", "--trace")
        assert code == 0, err
        sizes[depth] = len(out)
        trace = json.loads(out)["trace"]
        assert len(trace) == 3
        for tick in trace:
            ids = tick["nodes"]
            assert len(ids) == depth + 1  # every node of the chain, the leaf included
            # the longest id is the address of the deepest addressed node: "t:0.0.….0"
            assert max(map(len, ids)) == len("t:") + 2 * names.MAX_ADDRESS - 1
            deep = [i for i in ids if "~" in i]
            assert len(deep) == depth - names.MAX_ADDRESS and max(map(len, deep)) < 12
            assert {names.parse_node_id(i)[1] for i in deep} == set(
                range(names.MAX_ADDRESS + 1, depth + 1)
            )
    assert sizes[10_000] < 2.2 * sizes[5_000]  # linear (address ids: 4 times as big)
    replay = tmp_path / "run.json"
    replay.write_text(out)
    dot = tmp_path / "deep.dot"
    code, _, err = run(capsys, "render", str(src), "--highlight", str(replay), "-o", str(dot))
    assert code == 0, err
    text = dot.read_text()
    assert NOT_TICKED not in text  # every node, the deepest included, has its colour
    leaf = next(line for line in text.splitlines() if line.lstrip().startswith('"t:~10000"'))
    assert any(colour in leaf for colour in STATUS_COLOURS.values()), leaf


def test_render_expand_of_a_long_chain(tmp_path, capsys):
    src = tmp_path / "chain.bt"
    src.write_text(chain(3_000))
    dot = tmp_path / "chain.dot"
    code, _, err = run(capsys, "render", str(src), "--expand", "-o", str(dot))
    assert code == 0, err


def test_a_long_string_literal_parses(tmp_path, capsys):
    src = tmp_path / "s.bt"
    src.write_text('tree main: say("' + "a" * 1_000_000 + '")\n')
    code, out, err = run(capsys, "fmt", str(src))
    assert code == 0 and len(out) > 1_000_000, err


def test_big_generated_sources_compile_in_pieces_and_still_locate_errors(monkeypatch):
    import btc
    from btc import compiler

    # Unrolled code (no loops for wide nodes), so that the source is big.
    monkeypatch.setattr(compiler, "WIDE_CHILDREN", 10_000)

    v = btc.Vocabulary("v")

    @v.action
    def ok(ctx) -> btc.Status:
        return btc.SUCCESS

    @v.action
    def boom(ctx) -> btc.Status:
        raise ValueError("kaboom")

    src = "tree main:\n    sequence:\n" + "        ok\n" * 6000 + "        boom\n"
    tree = btc.compile(src, [v])
    assert len(tree.blueprint.codes) > 1
    with pytest.raises(btc.BTRuntimeError, match="boom") as info:
        tree.tick(None)
    assert (info.value.line, info.value.column) == (6003, 9)


@pytest.mark.parametrize("flag", ["--log", "--checkpoint", "-o"])
def test_learn_checks_every_output_before_learning(capsys, tmp_path, flag):
    level = tmp_path / "l.yaml"
    level.write_text(MAP)
    paths = {"-o": str(tmp_path / "out.bt")}
    paths[flag] = str(tmp_path / "missing" / "x")
    argv = ["learn", str(level), "--budget", "50", "--workers", "1", "-q"]
    for key, value in paths.items():
        argv += [key, value]
    code, _, err = run(capsys, *argv)
    assert_user_error(code, err)
    assert "folder does not exist" in err
    assert not (tmp_path / "out.bt").exists()


def test_run_checks_the_gif_path_first(capsys, tmp_path):
    level = tmp_path / "l.yaml"
    level.write_text(MAP)
    tree = tmp_path / "t.bt"
    tree.write_text("import platformer\ntree main: right\n")
    (tmp_path / "g.gif").mkdir()
    code, _, err = run(capsys, "run", str(tree), str(level), "--gif", str(tmp_path / "g.gif"))
    assert_user_error(code, err)
    assert "directory" in err
