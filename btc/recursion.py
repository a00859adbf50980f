"""Running recursive tree code on very deep trees.

Walkers over the AST are clearest written recursively, but a tree 10,000 levels deep exceeds
Python's default recursion limit.  :func:`deep_call` runs a function in a helper thread with a
large stack and a raised recursion limit when the tree is deep, and directly otherwise.

Ticking does not use it (issue 13): the interpreter ticks and halts on an explicit stack, and a
compiled tree whose generated code would nest too deep ticks on that interpreter
(btc.compiler.DEEP_TICK).  The one exception is a path of more than
btc.interpreter.NESTED_DECORATORS vocabulary decorators, each of whose Python functions calls
its child.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from typing import TypeVar

__all__ = ["deep_call", "SHALLOW"]

T = TypeVar("T")

#: Depth below which the calling thread's stack is enough.
SHALLOW = 200

_STACK_BYTES = 512 * 1024 * 1024
_lock = threading.Lock()
_local = threading.local()


def deep_call(fn: Callable[..., T], *args, depth: int | None = None, **kwargs) -> T:
    """``fn(*args, **kwargs)``, on a big stack when ``depth`` is unknown or above SHALLOW."""
    if (depth is not None and depth < SHALLOW) or getattr(_local, "deep", False):
        return fn(*args, **kwargs)  # shallow, or already on a big stack
    result: list = []
    error: list[BaseException] = []

    def target() -> None:
        old = sys.getrecursionlimit()
        _local.deep = True
        try:
            sys.setrecursionlimit(max(old, 200_000))
            result.append(fn(*args, **kwargs))
        except BaseException as e:  # re-raised in the caller's thread
            error.append(e)
        finally:
            sys.setrecursionlimit(old)

    with _lock:  # threading.stack_size is process-wide; set it only around our thread start
        old_size = threading.stack_size()
        threading.stack_size(_STACK_BYTES)
        try:
            # daemon: Ctrl-C or SIGTERM in the caller must not wait for the work to finish
            thread = threading.Thread(target=target, name="btc-deep", daemon=True)
            thread.start()
        finally:
            threading.stack_size(old_size)
    thread.join()
    if error:
        raise error[0]
    return result[0]
