"""btc: a language and toolkit for behavior trees.

``btc.parse`` turns ``.bt`` text into a :class:`btc.ast.Module` (raising
:class:`btc.BTSyntaxError`), ``btc.format`` turns a module back into canonical text,
``btc.compile`` checks a module against vocabularies and compiles it to Python, and the
resulting ``tree.tick(ctx)`` returns ``btc.SUCCESS``, ``btc.FAILURE`` or ``btc.RUNNING``.
README.md has a tour; docs/ has the references.
"""

from __future__ import annotations

import importlib as _importlib
import importlib.util as _importlib_util
import os as _os
import sys as _sys
from typing import Any as _Any

from btc import ast, display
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

# -- a checkout imports as an install does -------------------------------------------------------
# pyproject.toml installs grammar/ as btc.grammar and stdlib/ as btc.stdlib (package-dir), but in a
# checkout they sit beside btc/, not inside it.  Run from the repository root (`python -m btc`,
# `python -c "import btc"`, the docs' examples), Python imports this btc/ ahead of any install, and
# btc.stdlib and btc.grammar would not be found.  This finder gives them the installed names, as
# setuptools' editable finder does; an installed btc has both inside and never adds it.
_ROOT = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
#: The installed package name of each top-level folder of a checkout (pyproject.toml's package-dir).
_CHECKOUT_PACKAGES = {
    "btc.grammar": _os.path.join(_ROOT, "grammar"),
    "btc.stdlib": _os.path.join(_ROOT, "stdlib"),
}


class _CheckoutFinder:
    """Finds ``btc.grammar`` and ``btc.stdlib`` in a checkout's top-level folders."""

    @staticmethod
    def find_spec(fullname: str, path: _Any = None, target: _Any = None) -> _Any:
        folder = _CHECKOUT_PACKAGES.get(fullname)
        if folder is None:
            return None
        return _importlib_util.spec_from_file_location(
            fullname, _os.path.join(folder, "__init__.py"), submodule_search_locations=[folder]
        )


def _is_checkout() -> bool:
    here = _os.path.dirname(_os.path.abspath(__file__))
    return not _os.path.isdir(_os.path.join(here, "stdlib")) and all(
        _os.path.isfile(_os.path.join(folder, "__init__.py"))
        for folder in _CHECKOUT_PACKAGES.values()
    )


# Last on sys.meta_path: the ordinary finders (and an editable install's) are asked first.
if _is_checkout() and not any(type(f).__name__ == "_CheckoutFinder" for f in _sys.meta_path):
    _sys.meta_path.append(_CheckoutFinder())

__version__ = "0.1.0"


def _to_svg(obj: _Any, **options: _Any) -> str:
    # Jupyter pictures (btc.display): the renderer is imported on the first picture only.
    from btc.render import to_svg

    return to_svg(obj, **options)


display.register_svg(_to_svg)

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


def __getattr__(name: str) -> _Any:
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'btc' has no attribute {name!r}")
    module = _importlib.import_module(module_name)
    value = module if module_name == f"btc.{name}" else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names (``__all__``) and the module's dunders: no ``os``, ``sys`` or helper
    (issue 24)."""
    dunders = {name for name in globals() if name.startswith("__") and name.endswith("__")}
    return sorted(set(__all__) | dunders)


del annotations  # the __future__ feature, not part of the API
