"""``btc lsp``, driven over stdio as an editor drives it (issue 26).

Each test starts ``python -m btc lsp --stdio`` and talks JSON-RPC to it with the small client of
tests/lspclient.py: initialize, didOpen, didChange, requests, shutdown, exit.  The hostile
files (deep, wide, exponential, malformed) must get their diagnostics and answers without a
crash or a hang, in bounded memory.  Without the ``lsp`` extra (pygls) these tests are skipped,
all but the one that checks the message ``btc lsp`` gives then.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from lspclient import Client, ServerError, uri

ROOT = Path(__file__).resolve().parents[1]
NAV = ROOT / "examples" / "features" / "nav.py"

try:
    import pygls  # noqa: F401

    HAVE_PYGLS = True
except ImportError:
    HAVE_PYGLS = False

needs_pygls = pytest.mark.skipif(
    not HAVE_PYGLS, reason="btc lsp needs the lsp extra: pip install -e '.[lsp]' (pygls)"
)

#: a memory bound for the hostile files, far above what they need (tens of MB); a server that
#: expanded an exponential file would pass it by orders of magnitude
MEMORY = 1 << 30


@pytest.fixture
def client():
    c = Client()
    yield c
    c.kill()


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def start(client: Client, root: Path, options=None, **caps) -> dict:
    return client.initialize(root, options, **caps)


def check_json(path: Path, *vocab: str) -> list[dict]:
    """``btc check --output-format json`` of ``path``: its diagnostics."""
    argv = [sys.executable, "-m", "btc", "check", str(path), "--output-format", "json"]
    for spec in vocab:
        argv += ["--vocab", spec]
    out = subprocess.run(argv, capture_output=True, text=True, cwd=path.parent, timeout=120)
    return json.loads(out.stdout)["diagnostics"]


def lsp_range(line: int, column: int, end_line: int, end_column: int) -> dict:
    return {
        "start": {"line": line, "character": column},
        "end": {"line": end_line, "character": end_column},
    }


def apply(text: str, edits: list[dict]) -> str:
    """``text`` with the TextEdits applied (ranges in characters: the tests' text is ASCII)."""
    lines = text.split("\n")
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line) + 1)

    def offset(p):
        return offsets[p["line"]] + p["character"]

    for e in sorted(edits, key=lambda e: offset(e["range"]["start"]), reverse=True):
        text = (
            text[: offset(e["range"]["start"])] + e["newText"] + text[offset(e["range"]["end"]) :]
        )
    return text


LIB = "import platformer\n\n# jumps over what is ahead\ntree jump_over: sequence(can_jump, jump)\n"
MAIN = """import platformer
import "lib.bt"

tree main:
    fallback:
        jupm
        jump_over
        repeat(2) right
        enemy(1, 0)
"""


# -- the extra ------------------------------------------------------------------------------------


def test_without_pygls_btc_lsp_says_how_to_install_it_and_exits_2():
    code = (
        "import sys; sys.modules['pygls'] = None; sys.modules['lsprotocol'] = None\n"
        "from btc.cli import main; sys.exit(main(['lsp']))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "btc lsp: error:" in out.stderr and "pip install 'btc[lsp]'" in out.stderr
    assert "Traceback" not in out.stderr


# -- the session --------------------------------------------------------------------------------


@needs_pygls
def test_initialize_announces_every_feature(client, tmp_path):
    caps = start(client, tmp_path)["capabilities"]
    for provider in (
        "hoverProvider",
        "completionProvider",
        "definitionProvider",
        "referencesProvider",
        "renameProvider",
        "documentFormattingProvider",
        "documentSymbolProvider",
        "codeActionProvider",
    ):
        assert caps.get(provider), provider


@needs_pygls
def test_shutdown_then_exit_ends_the_server_with_0(client, tmp_path):
    start(client, tmp_path)
    assert client.close() == 0


@needs_pygls
def test_exit_without_shutdown_ends_the_server_with_1(client, tmp_path):
    start(client, tmp_path)
    client.notify("exit")
    assert client.process.wait(60) == 1


@needs_pygls
def test_the_server_ends_when_the_editor_closes_its_input(client, tmp_path):
    start(client, tmp_path)
    client.process.stdin.close()
    assert client.process.wait(60) == 1  # no shutdown came first


# -- diagnostics ---------------------------------------------------------------------------------


@needs_pygls
def test_every_checker_message_is_a_diagnostic_with_the_same_range(client, tmp_path):
    path = write(
        tmp_path,
        "bad.bt",
        "import platformer\n\ntree main:\n    sequence:\n        jupm\n"
        "        enemy(1)\n        parallel(3, jump, right)\n        nott jump\n"
        "        fallback()\n\ntree unused: right\n",
    )
    expected = check_json(path)
    assert len(expected) >= 5
    start(client, tmp_path)
    got = client.diagnostics(client.open(path))
    assert [(d["message"], d["severity"]) for d in got] == [
        (e["message"], 1 if e["severity"] == "error" else 2) for e in expected
    ]
    for d, e in zip(got, expected, strict=True):
        assert d["range"]["start"] == {"line": e["line"] - 1, "character": e["column"] - 1}
        if e["end_column"] is not None:
            assert d["range"]["end"] == {"line": e["line"] - 1, "character": e["end_column"] - 1}


@needs_pygls
def test_a_syntax_error_is_a_diagnostic_at_its_place(client, tmp_path):
    path = write(tmp_path, "broken.bt", "import platformer\ntree main:\n    sequence(jump,\n")
    [expected] = check_json(path)
    start(client, tmp_path)
    [got] = client.diagnostics(client.open(path))
    assert got["message"] == expected["message"]
    assert got["range"]["start"] == {
        "line": expected["line"] - 1,
        "character": expected["column"] - 1,
    }


@needs_pygls
def test_a_change_is_checked_again(client, tmp_path):
    path = write(tmp_path, "main.bt", MAIN)
    write(tmp_path, "lib.bt", LIB)
    start(client, tmp_path)
    u = client.open(path)
    assert len(client.diagnostics(u, 1)) == 1
    # an incremental change: jupm -> jump
    client.change(u, 2, "jump", lsp_range(5, 8, 5, 12))
    assert client.diagnostics(u, 2) == []


@needs_pygls
def test_a_burst_of_changes_ends_with_the_diagnostics_of_the_last(client, tmp_path):
    path = write(tmp_path, "main.bt", "import platformer\ntree main: jump\n")
    start(client, tmp_path, {"debounce": 1.0})
    u = client.open(path)
    client.diagnostics(u, 1)
    for version, name in enumerate(["j", "ju", "jum", "jumpp"], start=2):
        client.change(u, version, f"import platformer\ntree main: {name}\n")
    [last] = client.diagnostics(u, 5)
    assert "'jumpp'" in last["message"]
    stale = [
        n
        for n in client.notifications
        if n["method"] == "textDocument/publishDiagnostics" and n["params"]["version"] in (2, 3)
    ]
    assert stale == []  # the checks of the versions superseded within the debounce never ran


@needs_pygls
def test_a_problem_in_an_imported_file_is_shown_at_the_import_with_its_place(client, tmp_path):
    write(tmp_path, "lib.bt", "import platformer\ntree helper: jupm\n")
    path = write(tmp_path, "main.bt", 'import platformer\nimport "lib.bt"\ntree main: helper\n')
    start(client, tmp_path)
    [d] = client.diagnostics(client.open(path))
    assert d["range"]["start"]["line"] == 1
    assert "lib.bt:2:14" in d["message"] and "'jupm'" in d["message"]
    [related] = d["relatedInformation"]
    assert related["location"]["uri"] == uri(tmp_path / "lib.bt")
    assert related["location"]["range"] == lsp_range(1, 13, 1, 17)


@needs_pygls
def test_a_tree_defined_twice_names_the_first_definition_as_related(client, tmp_path):
    write(tmp_path, "lib.bt", "import platformer\ntree step: jump\n")
    path = write(tmp_path, "main.bt", 'import "lib.bt"\ntree main: step\ntree step: right\n')
    start(client, tmp_path)
    [d] = client.diagnostics(client.open(path))
    assert "defined twice" in d["message"]
    [related] = d["relatedInformation"]
    assert related["location"]["uri"] == uri(tmp_path / "lib.bt")
    assert related["location"]["range"]["start"] == {"line": 1, "character": 0}


@needs_pygls
def test_editing_an_imported_file_checks_its_open_importers_again(client, tmp_path):
    lib = write(tmp_path, "lib.bt", LIB)
    path = write(tmp_path, "main.bt", MAIN.replace("jupm", "jump"))
    start(client, tmp_path)
    u = client.open(path)
    assert client.diagnostics(u) == []
    lib_uri = client.open(lib)
    client.diagnostics(lib_uri)
    client.change(lib_uri, 2, LIB.replace("jump_over", "hop"))
    # main.bt uses jump_over, which the unsaved lib.bt lost
    published = client.wait(
        "textDocument/publishDiagnostics", lambda p: p["uri"] == u and p["diagnostics"]
    )
    [d] = published["diagnostics"]
    assert "'jump_over'" in d["message"]


@needs_pygls
def test_an_imported_file_changed_on_disk_checks_its_open_importers_again(client, tmp_path):
    lib = write(tmp_path, "lib.bt", LIB)
    path = write(tmp_path, "main.bt", MAIN.replace("jupm", "jump"))
    start(client, tmp_path)
    u = client.open(path)
    assert client.diagnostics(u) == []
    lib.write_text(LIB.replace("jump_over", "hop"))
    client.notify("workspace/didChangeWatchedFiles", {"changes": [{"uri": uri(lib), "type": 2}]})
    [d] = client.diagnostics(u)
    assert "'jump_over'" in d["message"]


@needs_pygls
def test_hover_on_an_import_out_of_the_folder_does_not_show_the_file(client, tmp_path):
    outside = write(tmp_path / "elsewhere", "secret.bt", "tree zq81_secret_tree: jump\n")
    project = tmp_path / "project"
    project.mkdir()
    (project / "lib.bt").symlink_to(outside)
    path = write(project, "main.bt", 'import platformer\nimport "lib.bt"\ntree main: jump\n')
    start(client, project)
    u = client.open(path)
    client.diagnostics(u)
    text = client.request("textDocument/hover", client.at(u, 1, 10))["contents"]["value"]
    assert "not shown" in text and "zq81" not in text


@needs_pygls
def test_a_closed_document_has_its_diagnostics_cleared(client, tmp_path):
    path = write(tmp_path, "main.bt", "tree main: jupm\n")
    start(client, tmp_path)
    u = client.open(path)
    assert client.diagnostics(u)
    client.notify("textDocument/didClose", {"textDocument": {"uri": u}})
    assert client.diagnostics(u) == []


@needs_pygls
def test_columns_are_utf16_code_units_by_default(client, tmp_path):
    # "🦖" is one character, two UTF-16 code units
    path = write(
        tmp_path,
        "emoji.bt",
        'import platformer\ntree main: sequence(jump, not obstacle("🦖"), jupm)\n',
    )
    start(client, tmp_path)
    diagnostics = client.diagnostics(client.open(path))
    [unknown] = [d for d in diagnostics if "'jupm'" in d["message"]]
    line = 'tree main: sequence(jump, not obstacle("🦖"), jupm)'
    column = line.index("jupm") + 1  # characters, plus the emoji's second code unit
    assert unknown["range"]["start"] == {"line": 1, "character": column}


@needs_pygls
def test_columns_are_utf8_bytes_when_the_editor_asks_for_them(client, tmp_path):
    line = 'tree main: sequence(not obstacle("é"), jupm, jump)'
    path = write(tmp_path, "accent.bt", "import platformer\n" + line + "\n")
    result = start(client, tmp_path, general={"positionEncodings": ["utf-8"]})
    assert result["capabilities"]["positionEncoding"] == "utf-8"
    u = client.open(path)
    [unknown] = [d for d in client.diagnostics(u) if "'jupm'" in d["message"]]
    column = len(line[: line.index("jupm")].encode("utf-8"))
    assert unknown["range"] == lsp_range(1, column, 1, column + 4)
    jump = len(line[: line.index("jump)")].encode("utf-8"))
    hover = client.request("textDocument/hover", client.at(u, 1, jump + 1))
    assert hover["contents"]["value"].startswith("```\naction jump")
    assert hover["range"] == lsp_range(1, jump, 1, jump + 4)


# -- code actions -------------------------------------------------------------------------------


def quick_fixes(client: Client, u: str, diagnostics: list[dict]) -> list[dict]:
    """The one quick fix offered for each diagnostic with a did-you-mean (its edit)."""
    edits = []
    for d in diagnostics:
        if "did you mean" not in d["message"]:
            continue
        actions = client.request(
            "textDocument/codeAction",
            {"textDocument": {"uri": u}, "range": d["range"], "context": {"diagnostics": [d]}},
        )
        [fix] = [a for a in actions if a["diagnostics"][0]["message"] == d["message"]]
        assert fix["kind"] == "quickfix"
        [edit] = fix["edit"]["changes"][u]
        assert edit["newText"] == d["message"].split("did you mean '")[1].split("'")[0]
        edits.append(edit)
    return edits


@needs_pygls
@pytest.mark.parametrize(
    "text, typos",
    [
        (
            "import platformer\n\ntree main:\n    sequence:\n        jupm\n"
            "        nott jump\n        rigth\n        jump_ovr\n\ntree jump_over: jump\n",
            4,
        ),
        ("import platfromer\ntree main: jump\n", 1),
        ("import platformer\ntree main:\n    sequnce:\n        jump\n        right\n", 1),
    ],
    ids=["leaves, decorators and trees", "a vocabulary", "a control"],
)
def test_every_did_you_mean_has_a_quick_fix_that_fixes_it(client, tmp_path, text, typos):
    path = write(tmp_path, "typos.bt", text)
    start(client, tmp_path)
    u = client.open(path)
    edits = quick_fixes(client, u, client.diagnostics(u))
    assert len(edits) == typos
    path.write_text(apply(text, edits))
    assert check_json(path) == []


@needs_pygls
def test_a_syntax_error_with_a_did_you_mean_has_a_quick_fix(client, tmp_path):
    text = "import platformer\ntre main: jump\n"
    path = write(tmp_path, "kw.bt", text)
    start(client, tmp_path)
    u = client.open(path)
    [d] = client.diagnostics(u)
    assert "did you mean 'tree'" in d["message"]
    [fix] = client.request(
        "textDocument/codeAction",
        {"textDocument": {"uri": u}, "range": d["range"], "context": {"diagnostics": [d]}},
    )
    assert apply(text, fix["edit"]["changes"][u]) == "import platformer\ntree main: jump\n"


# -- hover, completion ---------------------------------------------------------------------------


@needs_pygls
def test_hover_on_a_leaf_shows_its_signature_and_docstring(client, tmp_path):
    path = write(tmp_path, "main.bt", MAIN)
    write(tmp_path, "lib.bt", LIB)
    start(client, tmp_path)
    u = client.open(path)
    hover = client.request("textDocument/hover", client.at(u, 8, 10))
    text = hover["contents"]["value"]
    assert "condition enemy(dx: int, dy: int)" in text and "platformer" in text
    assert "An enemy is in the cell" in text  # the function's docstring
    assert hover["range"] == lsp_range(8, 8, 8, 13)


@needs_pygls
def test_hover_on_a_tree_reference_shows_its_definition_and_comment(client, tmp_path):
    path = write(tmp_path, "main.bt", MAIN)
    write(tmp_path, "lib.bt", LIB)
    start(client, tmp_path)
    u = client.open(path)
    text = client.request("textDocument/hover", client.at(u, 6, 10))["contents"]["value"]
    assert "tree jump_over: sequence(can_jump, jump)" in text
    assert "lib.bt" in text and "jumps over what is ahead" in text


@needs_pygls
def test_completion_offers_keywords_decorators_leaves_with_parameters_and_trees(client, tmp_path):
    path = write(tmp_path, "main.bt", MAIN)
    write(tmp_path, "lib.bt", LIB)
    start(client, tmp_path)
    u = client.open(path)
    items = {
        i["label"]: i
        for i in client.request("textDocument/completion", client.at(u, 8, 8))["items"]
    }
    assert {"sequence", "fallback", "parallel", "not", "repeat"} <= set(items)
    assert items["enemy"]["detail"].startswith("condition enemy(dx: int, dy: int)")
    assert items["enemy"]["insertText"] == "enemy(${1:dx}, ${2:dy})"
    assert {"jump_over", "main"} <= set(items)


@needs_pygls
def test_completion_of_a_tree_with_parameters_is_a_snippet_of_them(client, tmp_path):
    text = (
        "import platformer\ntree main: sequence(approach(1, 0))\n"
        "tree approach(dx, dy): enemy({dx}, {dy})\n"
    )
    path = write(tmp_path, "params.bt", text)
    start(client, tmp_path)
    u = client.open(path)
    client.diagnostics(u)
    items = {
        i["label"]: i
        for i in client.request("textDocument/completion", client.at(u, 1, 20))["items"]
    }
    assert items["approach"]["detail"] == "tree approach(dx, dy)"
    assert items["approach"]["insertText"] == "approach(${1:dx}, ${2:dy})"


@needs_pygls
def test_hover_on_a_blackboard_key_shows_its_type_and_users(client, tmp_path):
    text = 'import nav\ntree main: sequence(find_pose("cup", {pose}), move_to({pose}))\n'
    path = write(tmp_path, "keys.bt", text)
    start(client, tmp_path, {"vocab": [f"{NAV}:vocabulary"]})
    u = client.open(path)
    assert client.diagnostics(u) == []
    column = text.split("\n")[1].index("{pose}") + 2
    value = client.request("textDocument/hover", client.at(u, 1, column))["contents"]["value"]
    assert value == "blackboard key `{pose}` (str) used by `find_pose`, `move_to`"


@needs_pygls
def test_completion_works_in_text_that_does_not_parse(client, tmp_path):
    path = write(tmp_path, "main.bt", "import platformer\ntree main:\n    sequence(\n")
    start(client, tmp_path)
    u = client.open(path)
    client.diagnostics(u)
    labels = {
        i["label"] for i in client.request("textDocument/completion", client.at(u, 2, 13))["items"]
    }
    assert {"jump", "enemy", "main"} <= labels


@needs_pygls
def test_completion_after_a_brace_offers_the_keys_in_use(client, tmp_path):
    text = (
        'import nav\ntree main:\n    sequence:\n        find_pose("cup", {cup_pose})\n'
        "        move_to({})\n"
    )
    path = write(tmp_path, "ports.bt", text)
    start(client, tmp_path, {"vocab": [f"{NAV}:vocabulary"]})
    u = client.open(path)
    client.diagnostics(u)
    items = client.request("textDocument/completion", client.at(u, 4, 17))["items"]
    assert [i["label"] for i in items] == ["cup_pose"]


@needs_pygls
def test_completion_after_import_offers_vocabularies_and_files(client, tmp_path):
    write(tmp_path, "lib.bt", LIB)
    path = write(tmp_path, "main.bt", 'import \nimport "\ntree main: jump\n')
    start(client, tmp_path)
    u = client.open(path)
    vocabularies = client.request("textDocument/completion", client.at(u, 0, 7))["items"]
    assert "platformer" in {i["label"] for i in vocabularies}
    files = client.request("textDocument/completion", client.at(u, 1, 8))["items"]
    assert {i["label"] for i in files} == {"lib.bt"}


@needs_pygls
def test_a_vocabulary_from_the_initialization_options_is_in_scope(client, tmp_path):
    path = write(tmp_path, "ports.bt", (ROOT / "examples/features/ports.bt").read_text())
    start(client, tmp_path, {"vocab": [f"{NAV}:vocabulary"]})
    u = client.open(path)
    assert client.diagnostics(u) == []
    text = client.request("textDocument/hover", client.at(u, 5, 10))["contents"]["value"]
    assert "action move_to(place: str)" in text


@needs_pygls
def test_a_vocabulary_file_of_the_options_is_found_from_the_workspace_folder(client, tmp_path):
    write(tmp_path, "vocab/nav.py", NAV.read_text())
    path = write(tmp_path, "ports.bt", (ROOT / "examples/features/ports.bt").read_text())
    start(client, tmp_path, {"vocab": ["vocab/nav.py:vocabulary"]})
    assert client.diagnostics(client.open(path)) == []


@needs_pygls
def test_the_project_settings_of_a_file_give_its_vocabularies(client, tmp_path):
    (tmp_path / ".git").mkdir()
    write(tmp_path, "nav.py", NAV.read_text())
    write(tmp_path, "btc.toml", 'vocab = ["nav.py:vocabulary"]\n')
    path = write(tmp_path, "trees/ports.bt", (ROOT / "examples/features/ports.bt").read_text())
    start(client, tmp_path)
    u = client.open(path)
    assert client.diagnostics(u) == []
    text = client.request("textDocument/hover", client.at(u, 5, 10))["contents"]["value"]
    assert "action move_to(place: str)" in text


@needs_pygls
def test_isolated_ignores_the_project_settings(tmp_path):
    (tmp_path / ".git").mkdir()
    write(tmp_path, "nav.py", NAV.read_text())
    write(tmp_path, "btc.toml", 'vocab = ["nav.py:vocabulary"]\n')
    path = write(tmp_path, "ports.bt", (ROOT / "examples/features/ports.bt").read_text())
    c = Client([sys.executable, "-m", "btc", "lsp", "--isolated"])
    try:
        start(c, tmp_path)
        assert any("nav" in d["message"] for d in c.diagnostics(c.open(path)))
    finally:
        c.kill()


@needs_pygls
def test_a_vocabulary_given_with_vocab_on_the_command_line_is_in_scope(tmp_path):
    path = write(tmp_path, "ports.bt", (ROOT / "examples/features/ports.bt").read_text())
    c = Client([sys.executable, "-m", "btc", "lsp", "--vocab", f"{NAV}:vocabulary"])
    try:
        start(c, tmp_path)
        assert c.diagnostics(c.open(path)) == []
    finally:
        c.kill()


@needs_pygls
def test_a_vocabulary_that_prints_when_imported_does_not_break_the_protocol(tmp_path):
    noisy = write(
        tmp_path,
        "noisy.py",
        "import btc\nprint('hello from a vocabulary')\nvocabulary = btc.Vocabulary('noisy')\n"
        "@vocabulary.action\ndef wave(ctx) -> btc.Status:\n    return btc.SUCCESS\n",
    )
    path = write(tmp_path, "main.bt", "import noisy\ntree main: wave\n")
    c = Client([sys.executable, "-m", "btc", "lsp", "--vocab", f"{noisy}:vocabulary"])
    try:
        start(c, tmp_path)
        assert c.diagnostics(c.open(path)) == []
    finally:
        c.kill()
    assert b"hello from a vocabulary" in c.stderr


@needs_pygls
def test_a_vocabulary_that_does_not_load_is_reported_to_the_editor(client, tmp_path):
    start(client, tmp_path, {"vocab": ["no_such_module_zz:vocabulary"]})
    message = client.wait("window/showMessage")
    assert message["type"] == 1 and "no_such_module_zz" in message["message"]


# -- definition, references, rename --------------------------------------------------------------


@needs_pygls
def test_definition_of_a_tree_goes_to_the_imported_file(client, tmp_path):
    path = write(tmp_path, "main.bt", MAIN)
    write(tmp_path, "lib.bt", LIB)
    start(client, tmp_path)
    u = client.open(path)
    [location] = client.request("textDocument/definition", client.at(u, 6, 12))
    assert location == {"uri": uri(tmp_path / "lib.bt"), "range": lsp_range(3, 5, 3, 14)}


@needs_pygls
def test_definition_of_a_file_import_is_the_file(client, tmp_path):
    path = write(tmp_path, "main.bt", MAIN)
    write(tmp_path, "lib.bt", LIB)
    start(client, tmp_path)
    u = client.open(path)
    [location] = client.request("textDocument/definition", client.at(u, 1, 10))
    assert location["uri"] == uri(tmp_path / "lib.bt")


def project(tmp_path: Path) -> Path:
    """lib.bt defines step; a.bt and sub/b.bt use it; c.bt has a step of its own."""
    write(tmp_path, "lib.bt", "import platformer\ntree step: jump\n")
    write(tmp_path, "a.bt", 'import "lib.bt"\ntree main: sequence(step, step)\n')
    write(tmp_path, "sub/b.bt", 'import "../lib.bt"\ntree main: fallback(step, right)\n')
    write(tmp_path, "c.bt", "import platformer\ntree main: step\ntree step: right\n")
    return tmp_path / "a.bt"


@needs_pygls
def test_references_of_a_tree_are_found_in_every_file_that_uses_it(client, tmp_path):
    a = project(tmp_path)
    start(client, tmp_path)
    u = client.open(a)
    found = client.request(
        "textDocument/references",
        {**client.at(u, 1, 21), "context": {"includeDeclaration": True}},
    )
    places = sorted((Path(f["uri"]).name, f["range"]["start"]["character"]) for f in found)
    assert places == [("a.bt", 20), ("a.bt", 26), ("b.bt", 20), ("lib.bt", 5)]


@needs_pygls
def test_references_of_a_file_import_are_the_imports_of_that_file(client, tmp_path):
    a = project(tmp_path)
    start(client, tmp_path)
    u = client.open(a)
    found = client.request(
        "textDocument/references",
        {**client.at(u, 0, 9), "context": {"includeDeclaration": True}},
    )
    assert sorted((Path(f["uri"]).name, f["range"]["start"]["character"]) for f in found) == [
        ("a.bt", 7),
        ("b.bt", 7),
    ]


@needs_pygls
def test_rename_of_a_tree_edits_its_definition_and_every_use(client, tmp_path):
    a = project(tmp_path)
    start(client, tmp_path)
    u = client.open(a)
    edit = client.request("textDocument/rename", {**client.at(u, 1, 21), "newName": "hop"})
    changes = edit["changes"]
    assert set(changes) == {uri(tmp_path / n) for n in ("a.bt", "sub/b.bt", "lib.bt")}
    for name in ("a.bt", "sub/b.bt", "lib.bt"):
        file = tmp_path / name
        file.write_text(apply(file.read_text(), changes[uri(file)]))
    assert (tmp_path / "a.bt").read_text() == 'import "lib.bt"\ntree main: sequence(hop, hop)\n'
    assert (tmp_path / "lib.bt").read_text() == "import platformer\ntree hop: jump\n"
    assert check_json(tmp_path / "a.bt") == [] and check_json(tmp_path / "sub/b.bt") == []
    assert "step" in (tmp_path / "c.bt").read_text()  # its own step, untouched


@needs_pygls
def test_rename_to_something_that_is_no_name_is_refused(client, tmp_path):
    a = project(tmp_path)
    start(client, tmp_path)
    u = client.open(a)
    with pytest.raises(ServerError, match="not a name"):
        client.request("textDocument/rename", {**client.at(u, 1, 21), "newName": "sequence"})
    assert b"Traceback" not in client.stderr


@needs_pygls
def test_rename_of_a_leaf_that_is_no_tree_is_refused(client, tmp_path):
    path = write(tmp_path, "main.bt", "import platformer\ntree main: jump\n")
    start(client, tmp_path)
    u = client.open(path)
    with pytest.raises(ServerError, match="only a tree"):
        client.request("textDocument/rename", {**client.at(u, 1, 12), "newName": "hop"})


# -- symbols, formatting -------------------------------------------------------------------------


@needs_pygls
def test_document_symbols_are_the_trees(client, tmp_path):
    path = write(tmp_path, "mario.bt", (ROOT / "examples" / "mario.bt").read_text())
    start(client, tmp_path)
    u = client.open(path)
    symbols = client.request("textDocument/documentSymbol", {"textDocument": {"uri": u}})
    assert [s["name"] for s in symbols] == ["main", "shoot_ahead", "jump_over"]
    text = path.read_text().split("\n")
    for s in symbols:
        r = s["selectionRange"]
        line = text[r["start"]["line"]]
        assert line[r["start"]["character"] : r["end"]["character"]] == s["name"]


@needs_pygls
def test_formatting_gives_what_btc_fmt_prints(client, tmp_path):
    text = "import platformer\ntree main:\n    fallback:\n        jump\n        right\n"
    path = write(tmp_path, "loose.bt", text)
    expected = subprocess.run(
        [sys.executable, "-m", "btc", "fmt", str(path)], capture_output=True, text=True, timeout=60
    ).stdout
    start(client, tmp_path)
    u = client.open(path)
    edits = client.request(
        "textDocument/formatting",
        {"textDocument": {"uri": u}, "options": {"tabSize": 4, "insertSpaces": True}},
    )
    assert apply(text, edits) == expected != text


@needs_pygls
def test_formatting_text_that_does_not_parse_changes_nothing_and_says_why(client, tmp_path):
    path = write(tmp_path, "broken.bt", "tree main:\n  sequence(\n")
    start(client, tmp_path)
    u = client.open(path)
    edits = client.request(
        "textDocument/formatting",
        {"textDocument": {"uri": u}, "options": {"tabSize": 4, "insertSpaces": True}},
    )
    assert edits == []
    assert "does not parse" in client.wait("window/showMessage")["message"]


# -- hostile and huge files ----------------------------------------------------------------------


def deep(n: int) -> str:
    return "import platformer\ntree t: " + "sequence*(" * n + "right" + ")" * n + "\n"


def deep_blocks(n: int) -> str:
    lines = ["import platformer", "tree t:"]
    lines += ["    " * (i + 1) + "sequence:" for i in range(n)]
    return "\n".join(lines + ["    " * (n + 1) + "right"]) + "\n"


def wide(n: int) -> str:
    return "import platformer\ntree t:\n    sequence:\n" + "        right\n" * n


def doubling(n: int, control: str) -> str:
    lines = ["import platformer"]
    lines += [f"tree t{i}: {control}(t{i + 1}, t{i + 1})" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def chain(n: int) -> str:
    lines = ["import platformer"] + [f"tree t{i}: t{i + 1}" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


HOSTILE = {
    "10,000 nested parentheses": deep(10_000),
    "2,000 nested blocks": deep_blocks(2_000),
    "20,000 children": wide(20_000),
    "sequence* doubling over 60 lines": doubling(60, "sequence*"),
    "sequence doubling over 60 lines": doubling(60, "sequence"),
    "a chain of 10,000 references": chain(10_000),
    "binary garbage": "tree main:\x00\x01\xff\ud800 jump\n",
    "an unclosed parenthesis 10,000 deep": "tree t: " + "sequence(" * 10_000 + "\n",
    "one 1 MB line": "tree main: " + "x" * 1_000_000 + "\n",
    "100,000 empty lines": "\n" * 100_000 + "tree main: jump\n",
}


@needs_pygls
@pytest.mark.parametrize("name", list(HOSTILE))
def test_a_hostile_file_gets_its_diagnostics_and_answers_in_bounded_memory(name, tmp_path):
    text = HOSTILE[name]
    path = tmp_path / "hostile.bt"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    c = Client()
    try:
        start(c, tmp_path)
        u = c.open(path, text)
        diagnostics = c.diagnostics(u)
        if name.startswith(("sequence", "binary", "an unclosed")):
            assert diagnostics and diagnostics[0]["severity"] == 1
        # every request still gets an answer on the file
        c.request("textDocument/documentSymbol", {"textDocument": {"uri": u}})
        c.request("textDocument/hover", c.at(u, 1, 10))
        c.request("textDocument/completion", c.at(u, 1, 10))
        c.request("textDocument/definition", c.at(u, 1, 10))
        c.request(
            "textDocument/formatting",
            {"textDocument": {"uri": u}, "options": {"tabSize": 4, "insertSpaces": True}},
        )
        # an edit at the end, checked again
        lines = text.split("\n")
        end = {"line": len(lines) - 1, "character": len(lines[-1])}
        c.change(u, 2, "# edited\n", {"start": end, "end": end})
        c.diagnostics(u, 2)
        memory = c.peak_memory()
        assert c.close() == 0
    finally:
        c.kill()
    assert b"Traceback" not in c.stderr and b"internal error" not in c.stderr
    if memory is not None:
        assert memory < MEMORY
