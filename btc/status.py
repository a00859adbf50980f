"""The three statuses a node returns (the paper, section 2)."""

from __future__ import annotations

import enum

__all__ = ["Status", "SUCCESS", "FAILURE", "RUNNING"]


class Status(enum.Enum):
    """Result of ticking a node.  Members are singletons: compare with ``is``."""

    SUCCESS = "success"
    FAILURE = "failure"
    RUNNING = "running"

    def __bool__(self) -> bool:  # pragma: no cover - guard against `if status:` mistakes
        raise TypeError("a Status has no truth value; compare it with `is Status.SUCCESS`")

    def __repr__(self) -> str:
        return f"Status.{self.name}"


SUCCESS = Status.SUCCESS
FAILURE = Status.FAILURE
RUNNING = Status.RUNNING
