// The btc extension: starts `btc lsp` (the language server of btc, docs/editors.md) for .bt
// files; highlighting comes from syntaxes/bt.tmLanguage.json (a copy of grammar/).
"use strict";

const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration("btc");
  const [command, ...args] = config.get("server.command", ["btc", "lsp"]);
  const server = { command, args, options: { env: process.env } };
  client = new LanguageClient(
    "btc",
    "btc lsp",
    { run: server, debug: server },
    {
      documentSelector: [{ language: "bt" }],
      initializationOptions: {
        vocab: config.get("vocab", []),
        debounce: config.get("debounce", 0),
      },
      synchronize: {
        fileEvents: vscode.workspace.createFileSystemWatcher("**/*.bt"),
      },
    }
  );
  context.subscriptions.push(
    vscode.workspace.onDidChangeConfiguration((event) => {
      if (event.affectsConfiguration("btc") && client) {
        client.restart();
      }
    })
  );
  client.start().catch((error) => {
    vscode.window.showErrorMessage(
      `btc: could not start '${[command, ...args].join(" ")}' (${error.message || error}); ` +
        "install btc with its lsp extra (pip install 'btc[lsp]') or set btc.server.command"
    );
  });
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
