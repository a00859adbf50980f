"""The VS Code extension of editors/vscode/ (issue 26) fits the repository: its grammar is the
repository's, its manifest names files that exist, and it starts a verb btc has."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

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


#: Loads extension.js in Node with stand-ins for the two modules only VS Code provides (the
#: editor API and its language client) and prints what the extension asked of them.
ACTIVATE = r"""
const Module = require("module");
const calls = [];
const settings = JSON.parse(process.argv[2]);
const vscode = {
  workspace: {
    getConfiguration: (section) => ({
      get: (key, fallback) => (key in settings ? settings[key] : fallback),
    }),
    createFileSystemWatcher: (glob) => ({ glob }),
    onDidChangeConfiguration: (listener) => ({ dispose() {} }),
  },
  window: { showErrorMessage: (message) => calls.push({ error: message }) },
};
class LanguageClient {
  constructor(id, name, server, client) {
    calls.push({ id, name, server, client });
  }
  start() { return Promise.resolve(); }
  stop() { return Promise.resolve(); }
}
const load = Module._load;
Module._load = function (request, parent, isMain) {
  if (request === "vscode") return vscode;
  if (request === "vscode-languageclient/node") return { LanguageClient };
  return load.apply(this, arguments);
};
const extension = require(process.argv[1]);
extension.activate({ subscriptions: [] });
setTimeout(() => console.log(JSON.stringify(calls)), 10);
"""


def activate(settings: dict) -> list:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node (Node.js) is not installed: the extension cannot be loaded")
    out = subprocess.run(
        [node, "-e", ACTIVATE, str(VSCODE / "extension.js"), json.dumps(settings)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_the_extension_starts_the_server_command_with_the_settings_as_options():
    [call] = activate({"server.command": ["/venv/bin/btc", "lsp"], "vocab": ["nav.py:vocabulary"]})
    assert call["server"]["run"]["command"] == "/venv/bin/btc"
    assert call["server"]["run"]["args"] == ["lsp"]
    assert call["client"]["documentSelector"] == [{"language": "bt"}]
    assert call["client"]["initializationOptions"] == {
        "vocab": ["nav.py:vocabulary"],
        "debounce": 0,
    }


def test_the_extension_starts_btc_lsp_when_nothing_is_set():
    [call] = activate({})
    assert [call["server"]["run"]["command"], *call["server"]["run"]["args"]] == ["btc", "lsp"]
