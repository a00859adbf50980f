"""btc: a language and toolkit for behavior trees.

``btc.parse`` turns ``.bt`` text into a :class:`btc.ast.Module` (raising
:class:`btc.BTSyntaxError`), ``btc.format`` turns a module back into canonical text,
``btc.compile`` checks a module against vocabularies and compiles it to Python, and the
resulting ``tree.tick(ctx)`` returns ``btc.SUCCESS``, ``btc.FAILURE`` or ``btc.RUNNING``.
README.md has a tour; docs/ has the references.
"""

from __future__ import annotations

import importlib
from typing import Any

from btc import ast
from btc.errors import (
    BTCheckError,
    BTError,
    BTImportError,
    BTRuntimeError,
    BTSyntaxError,
    Diagnostic,
)
from btc.status import FAILURE, RUNNING, SUCCESS, Status
from btc.vocabulary import Output, Vocabulary, register

__version__ = "0.1.0"

# The rest of the API is loaded on first use, so `import btc` stays cheap.
_LAZY = {
    "parse": "btc.parser",
    "parse_file": "btc.parser",
    "parse_expr": "btc.parser",
    "format": "btc.formatter",
    "check": "btc.checker",
    "compile": "btc.compiler",
    "Tree": "btc.compiler",
    "interpret": "btc.interpreter",
    "Interpreter": "btc.interpreter",
    "render": "btc.render",
    "to_dot": "btc.render",
    "to_networkx": "btc.graph",
    "trace": "btc.trace",
    "Blackboard": "btc.runtime",
    "StatefulAction": "btc.runtime",
    "StatefulDecorator": "btc.runtime",
}

__all__ = [
    "ast",
    "BTError",
    "BTSyntaxError",
    "BTCheckError",
    "BTImportError",
    "BTRuntimeError",
    "Diagnostic",
    "Status",
    "SUCCESS",
    "FAILURE",
    "RUNNING",
    "Vocabulary",
    "Output",
    "register",
    "__version__",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'btc' has no attribute {name!r}")
    module = importlib.import_module(module_name)
    value = module if module_name == f"btc.{name}" else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
