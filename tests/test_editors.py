"""The VS Code extension of editors/vscode/ (issue 26) fits the repository: its grammar is the
repository's, its manifest names files that exist, and it starts a verb btc has."""

from __future__ import annotations

import json
from pathlib import Path

from btc.cli import COMMANDS

ROOT = Path(__file__).resolve().parent.parent
VSCODE = ROOT / "editors" / "vscode"
MANIFEST = json.loads((VSCODE / "package.json").read_text(encoding="utf-8"))


def test_the_extension_grammar_is_a_copy_of_the_repository_grammar():
    ours = (VSCODE / "syntaxes" / "bt.tmLanguage.json").read_text(encoding="utf-8")
    assert ours == (ROOT / "grammar" / "bt.tmLanguage.json").read_text(encoding="utf-8"), (
        "copy grammar/bt.tmLanguage.json to editors/vscode/syntaxes/"
    )


def test_the_manifest_names_the_grammar_and_language_configuration_it_ships():
    [language] = MANIFEST["contributes"]["languages"]
    [grammar] = MANIFEST["contributes"]["grammars"]
    assert language["extensions"] == [".bt"] and grammar["language"] == language["id"]
    assert (VSCODE / language["configuration"]).is_file()
    tm = json.loads((VSCODE / grammar["path"]).read_text(encoding="utf-8"))
    assert grammar["scopeName"] == tm["scopeName"]
    json.loads((VSCODE / language["configuration"]).read_text(encoding="utf-8"))
    assert (VSCODE / MANIFEST["main"]).is_file()


def test_the_extension_starts_btc_lsp_by_default():
    setting = MANIFEST["contributes"]["configuration"]["properties"]["btc.server.command"]
    assert setting["default"] == ["btc", "lsp"] and "lsp" in COMMANDS
    assert "vscode-languageclient" in MANIFEST["dependencies"]
