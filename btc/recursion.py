"""Running bounded recursive code on a big stack.

No command recurses in proportion to a tree's depth (issue 13): parsing, checking, the
formatter, rendering, statistics, XML and JSON both ways (btc.jsontext) and ticking and halting
(btc.interpreter's explicit-stack evaluator) walk trees with explicit stacks, on the caller's
thread at Python's default recursion limit (tests/language/test_no_recursion.py runs them all
on a 256 KiB stack with this module's helper refusing unbounded depth).

:func:`deep_call` runs a function in a helper thread with a large stack and a raised recursion
limit when its ``depth`` (in frames) is unknown or above :data:`SHALLOW`, and directly otherwise.
Two callers are left, each for recursion that is bounded or documented:

* btc.compiler generates code for trees at most ``DEEP_TICK`` levels deep only (deeper trees
  tick on the evaluator), a few frames per level (``GENERATE_FRAMES``): at most ~1,800 frames,
  more than a caller may have left;
* btc.interpreter: a vocabulary decorator is a Python function that calls its child, so a path
  of vocabulary decorators nests one call per decorator; past
  btc.interpreter.NESTED_DECORATORS of them the rest runs here.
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
