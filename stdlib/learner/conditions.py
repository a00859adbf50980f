"""The stall tick, the τ window and the changed-conditions subtree (DESIGN.md §7 step 2).

The paper's learner looks at where the current tree T fails — Mario dies, or stops making
progress — and builds the condition part of a new rule from the conditions whose values changed
in the τ ticks before that moment: those that became true appear as conditions, those that
became false appear under ``not``, all in one ``sequence``.
"""

from __future__ import annotations

from collections.abc import Sequence as Seq

from btc.ast import Decorator, Leaf, Node, Sequence

__all__ = ["stall_tick", "changed_conditions", "condition_subtree", "rule_conditions"]


def stall_tick(xs: Seq[float], died: bool, tau: int) -> int:
    """The tick where the episode went wrong.

    A death is the last tick of the episode.  Otherwise it is the first tick after which Mario's
    best x does not improve for ``tau`` ticks (the paper's "no progress"); if the episode ended
    before that ever happened (time-out while still crawling forward), the last tick.
    """
    if not xs:
        return 0
    last = len(xs) - 1
    if died:
        return last
    best = xs[0]
    best_tick = 0
    for t, x in enumerate(xs):
        if x > best:
            best, best_tick = x, t
        elif t - best_tick >= tau:
            return best_tick
    return last


def changed_conditions(masks: Seq[int], stall: int, tau: int) -> tuple[int, int]:
    """``(became_true, became_false)`` bitmasks: the conditions whose value at ``stall`` differs
    from their value ``tau`` ticks earlier (the start of the window, clipped at tick 0)."""
    if not masks:
        return 0, 0
    stall = min(max(stall, 0), len(masks) - 1)
    before = masks[max(0, stall - tau)]
    after = masks[stall]
    return after & ~before, before & ~after


def condition_subtree(
    became_true: int, became_false: int, conditions: Seq[Leaf]
) -> tuple[Node, ...]:
    """The condition leaves of a rule, in the order of ``conditions``: a leaf for each bit of
    ``became_true``, ``not leaf`` for each bit of ``became_false``."""
    out: list[Node] = []
    for i, leaf in enumerate(conditions):
        bit = 1 << i
        if became_true & bit:
            out.append(leaf)
        elif became_false & bit:
            out.append(Decorator("not", (), leaf))
    return tuple(out)


def rule_conditions(
    xs: Seq[float],
    masks: Seq[int],
    died: bool,
    conditions: Seq[Leaf],
    tau: int,
    shift: int = 0,
) -> tuple[tuple[Node, ...], int]:
    """The condition leaves of the next rule and the tick they were read at.

    ``shift`` moves the window ``shift`` ticks earlier than the stall tick: the learner's
    retries use it when the window at the stall tick gave no useful rule (a fall into a gap is
    a death at the bottom of the screen; the decision point was at the edge, a few windows
    earlier).

    When nothing changed in the τ window (Mario stood still for long), the window is doubled
    until something changed or it reaches tick 0; if even then nothing changed, the conditions
    true at the stall tick are used, so the rule still fires where T failed.
    """
    stall = max(0, stall_tick(xs, died, tau) - shift)
    window = max(1, tau)
    while True:
        became_true, became_false = changed_conditions(masks, stall, window)
        if became_true or became_false:
            return condition_subtree(became_true, became_false, conditions), stall
        if window >= stall:
            break
        window *= 2
    mask = masks[min(stall, len(masks) - 1)] if masks else 0
    return condition_subtree(mask, 0, conditions), stall


def as_sequence(items: Seq[Node]) -> Node:
    """One node for a list of rule parts: the node itself when there is one."""
    return items[0] if len(items) == 1 else Sequence(items)
