"""``btc lsp``: a language server for ``.bt`` files (docs/editors.md).

Two parts, so that what the editor sees can be tested without an editor:

- :mod:`btc.lsp.analysis` knows the language: it parses and checks documents (open editors'
  text first, files on disk for the rest, each parsed once per change), and answers in plain
  tuples of 0-based lines and character columns: diagnostics with their ranges and related
  places, symbols, hover text, completions, definitions, references, renames, formatting and
  the did-you-mean fixes.  It needs nothing beyond btc.
- :mod:`btc.lsp.server` speaks the Language Server Protocol over stdio with pygls
  (``pip install 'btc[lsp]'``): it turns requests into calls of the analysis and its answers
  into protocol types, converting columns to the encoding the editor asked for.
"""
