// The btc extension: starts `btc lsp` (the language server of btc, docs/editors.md) for .bt
// files; highlighting comes from syntaxes/bt.tmLanguage.json (a copy of grammar/).
"use strict";

const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

// A client for the settings as they are now: the command that starts the server, and the
// initializationOptions it reads (vocab, debounce).
function start() {
  const config = vscode.workspace.getConfiguration("btc");
  const [command, ...args] = config.get("server.command", ["btc", "lsp"]);
  const server = { command, args, options: { env: process.env } };
  client = new LanguageClient(
    "btc",
    "btc lsp",
    { run: server, debug: server },
    {
      documentSelector: [{ language: "bt" }],
      // .bt files changed on disk (a checkout): the open files that import them are checked
      synchronize: { fileEvents: vscode.workspace.createFileSystemWatcher("**/*.bt") },
      initializationOptions: {
        vocab: config.get("vocab", []),
        debounce: config.get("debounce", 0),
      },
    }
  );
  client.start().catch((error) => {
    vscode.window.showErrorMessage(
      `btc: could not start '${[command, ...args].join(" ")}' (${error.message || error}); ` +
        "install btc with its lsp extra (pip install 'btc[lsp]') or set btc.server.command"
    );
  });
}

function activate(context) {
  start();
  context.subscriptions.push(
    vscode.workspace.onDidChangeConfiguration(async (event) => {
      if (!event.affectsConfiguration("btc")) {
        return;
      }
      const old = client;
      client = undefined;
      if (old) {
        await old.stop().catch(() => undefined);
      }
      start();
    })
  );
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
