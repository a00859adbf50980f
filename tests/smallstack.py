"""Running a test's work where recursion per level of a tree would fail (issue 13)."""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

#: The stack of the thread: a few hundred Python frames fit, not thousands.
STACK_BYTES = 256 * 1024


def on_small_stack(fn: Callable[[], T]) -> T:
    """``fn()`` in a thread with a 256 KiB stack at Python's default recursion limit (1,000)."""
    result: list = []
    error: list[BaseException] = []

    def target() -> None:
        try:
            result.append(fn())
        except BaseException as e:  # re-raised in the test's thread
            error.append(e)

    old_limit, old_size = sys.getrecursionlimit(), threading.stack_size()
    sys.setrecursionlimit(1000)
    threading.stack_size(STACK_BYTES)
    try:
        thread = threading.Thread(target=target)
        thread.start()
    finally:
        threading.stack_size(old_size)
    thread.join()
    sys.setrecursionlimit(old_limit)
    if error:
        raise error[0]
    return result[0]
