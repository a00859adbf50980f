"""Pictures of trees for Jupyter, reached without importing the renderer from below.

Nodes (:mod:`btc.ast`), compiled trees (:mod:`btc.compiler`) and interpreters show themselves as
SVG in Jupyter (``_repr_svg_``), but the renderer (:mod:`btc.render`) sits layers above them: it
labels leaves through the checker, which reads the AST (docs/architecture.md).  So they call
:func:`svg`, which calls the renderer registered with :func:`register_svg`; ``btc/__init__.py``,
the package's top, registers :func:`btc.render.to_svg` (imported on first use), so importing
any part of btc is enough.  Like the other imports of the core, this module imports nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["register_svg", "svg"]

_renderer: Callable[..., str] | None = None


def register_svg(renderer: Callable[..., str] | None) -> None:
    """Make ``renderer(obj, **options) -> SVG text`` the one :func:`svg` calls (None: none)."""
    global _renderer
    _renderer = renderer


def svg(obj: Any, **options: Any) -> str | None:
    """The SVG picture of ``obj``, or None when no renderer is registered or it fails (no
    graphviz ``dot`` binary): Jupyter then falls back to the text ``repr``."""
    renderer = _renderer
    if renderer is None:
        return None
    try:
        return renderer(obj, **options)
    except Exception:
        return None
