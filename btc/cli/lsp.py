"""``btc lsp``: the language server for editors, on standard input and output (docs/editors.md).

It needs the ``lsp`` extra (``pip install 'btc[lsp]'``: pygls and lsprotocol); without it the
verb says so and exits 2.  ``--vocab`` puts Python vocabularies in scope of every document, as
for ``btc check``; the editor may add more in its ``initializationOptions``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys

from btc.cli.common import ExitCode, add_vocab_option, vocabularies_from
from btc.errors import BTError

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Serve the Language Server Protocol for .bt files on standard input and output "
        "(diagnostics, hover, completion, definitions, references, rename, formatting, "
        "quick fixes); an editor starts it (docs/editors.md). Needs: pip install 'btc[lsp]'."
    )
    parser.add_argument(
        "--stdio",
        action="store_true",
        help="talk on standard input and output (the default and only transport; editors' "
        "clients pass it)",
    )
    add_vocab_option(parser)


def missing() -> list[str]:
    """The packages of the ``lsp`` extra that are not installed."""
    return [name for name in ("pygls", "lsprotocol") if importlib.util.find_spec(name) is None]


def execute(args: argparse.Namespace) -> int:
    absent = missing()
    if absent:
        raise BTError(
            f"the language server needs {' and '.join(absent)}, which are not installed; "
            "install them with: pip install 'btc[lsp]'"
        )
    # Standard output is the protocol's from now on: what a vocabulary module prints when it
    # is imported goes to standard error (serve writes the protocol to the real stdout).
    sys.stdout = sys.stderr
    vocabularies = vocabularies_from(args)
    from btc.lsp.server import serve

    find = None if args.isolated else _settings_vocabularies
    return ExitCode.OK if serve(vocabularies, find) == 0 else ExitCode.PROBLEMS


def _settings_vocabularies(path: str) -> list:
    """The vocabularies of the project settings that apply to ``path`` (docs/cli.md,
    "Project settings"); a settings file that cannot be used is logged, and gives none."""
    import logging

    from btc.settings import SettingsError, find_settings

    try:
        return find_settings(path).vocabularies()
    except SettingsError as e:
        logging.getLogger("btc.lsp").warning("%s", e)
        return []
