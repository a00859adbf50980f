"""A tiny deterministic corridor game with the learner's Task interface, for fast tests.

Cells 0..length; Mario starts at 0 and wins on reaching ``length``.  ``#`` cells are walls:
walking into one stalls, ``jump`` + ``right`` hops over it (two cells).  ``E`` cells hold an
enemy: walking into it kills, ``shoot`` removes the enemy in the next cell.  Conditions:
``wall(d)`` and ``enemy(d)`` for d = 1, 2 cells ahead.  Trees are run by a small interpreter
for the reactive subset (sequence, fallback, not, leaves), so these tests need no compiler.
"""

from __future__ import annotations

from btc.stdlib.learner.fitness import Outcome, Trace, canonical

from btc.ast import Decorator, Fallback, Leaf, Node, Sequence

ACTIONS = [Leaf("right"), Leaf("left"), Leaf("jump"), Leaf("shoot")]
CONDITIONS = [Leaf("wall", (1,)), Leaf("enemy", (1,)), Leaf("wall", (2,)), Leaf("enemy", (2,))]


def tick(node: Node, state: dict, keys: set, usage: dict | None = None, at: tuple = ()) -> bool:
    """Tick a node; True is SUCCESS (every action succeeds; there is no RUNNING here).

    With ``usage``, the status of every ticked node is or-ed into ``usage[address]`` (bit 1
    SUCCESS, bit 2 FAILURE: the learner's usage format)."""
    if isinstance(node, Leaf):
        if node.name in ("wall", "enemy"):
            cell = state["x"] + node.args[0]
            char = state["map"][cell] if cell < len(state["map"]) else "."
            ok = char == ("#" if node.name == "wall" else "E")
        else:
            keys.add(node.name)
            ok = True
    elif isinstance(node, Decorator):
        ok = not tick(node.child, state, keys, usage, (*at, 0))
    elif isinstance(node, Sequence | Fallback):
        go = isinstance(node, Sequence)
        ok = go
        for i, c in enumerate(node.children):
            if tick(c, state, keys, usage, (*at, i)) is not go:
                ok = not go
                break
    else:
        raise TypeError(node)
    if usage is not None:
        usage[at] = usage.get(at, 0) | (1 if ok else 2)
    return ok


class ToyTask:
    def __init__(self, maps: list[str], stall_ticks: int = 5, max_ticks: int = 200) -> None:
        self.maps = maps
        self.stall_ticks = stall_ticks
        self.max_ticks = max_ticks
        self.runs = 0

    @property
    def n_levels(self) -> int:
        return len(self.maps)

    def actions(self) -> list[Leaf]:
        return list(ACTIONS)

    def conditions(self) -> list[Leaf]:
        return list(CONDITIONS)

    def _mask(self, state: dict) -> int:
        return sum(1 << i for i, c in enumerate(CONDITIONS) if tick(c, state, set()))

    def effect(self, node: Node):
        """The keys a tree of actions presses when ticked (every action succeeds)."""
        if isinstance(node, Leaf):
            return None if node.name in ("wall", "enemy") else frozenset([node.name])
        if isinstance(node, Fallback):
            return self.effect(node.children[0])
        if isinstance(node, Sequence):
            parts = [self.effect(c) for c in node.children]
            return None if None in parts else frozenset().union(*parts)
        return None

    def canonical(self, node: Node) -> Node:
        return canonical(
            node, self.effect, lambda keys: [a for a in ACTIONS if a.name in keys], frozenset.union
        )

    def effectful(self, node: Node) -> bool:
        return isinstance(node, Leaf) and node.name not in ("wall", "enemy")

    def _play(self, node: Node | None, level: int, usage: dict | None = None):
        self.runs += 1
        state = {"x": 0, "map": list(self.maps[level])}
        goal = len(state["map"]) - 1
        xs, masks, pressed = [], [], []
        best, since, died = 0, 0, False
        for _ in range(self.max_ticks):
            xs.append(state["x"])
            masks.append(self._mask(state))
            keys: set = set()
            if node is not None:
                tick(node, state, keys, usage)
            pressed.append(frozenset(keys))
            x, m = state["x"], state["map"]
            if "shoot" in keys and m[x + 1] == "E":
                m[x + 1] = "."
            if "right" in keys:
                step = 2 if "jump" in keys and m[x + 1] == "#" else 1
                target = min(goal, x + step)
                if m[target] == "E":
                    died = True
                    break
                if m[target] != "#":
                    state["x"] = target
            elif "left" in keys and x > 0 and m[x - 1] not in "#E":
                state["x"] = x - 1
            if state["x"] >= goal:
                break
            if state["x"] > best:
                best, since = state["x"], 0
            else:
                since += 1
                if since >= self.stall_ticks:
                    break
        won = state["x"] >= goal
        fitness = 1.0 if won else 0.99 * max(state["x"], best) / goal
        status = "win" if won else ("dead" if died else "timeout")
        outcome = Outcome(fitness, won, len(xs), status, float(max(best, state["x"])))
        return outcome, xs, masks, died, pressed

    def run(self, node: Node | None, level: int) -> Outcome:
        return self._play(node, level)[0]

    def record(self, node: Node | None, level: int) -> tuple[Outcome, dict]:
        usage: dict = {}
        return self._play(node, level, usage)[0], usage

    def trace(self, node: Node | None, level: int) -> Trace:
        outcome, xs, masks, died, pressed = self._play(node, level)
        return Trace(tuple(xs), tuple(masks), tuple(CONDITIONS), died, outcome, tuple(pressed))


class SlowToyTask(ToyTask):
    """The toy game with ``delay`` seconds of wall time per episode, so that a batch is still
    running when a test hurts the cluster (a worker process must import it: it lives here)."""

    def __init__(self, maps: list[str], delay: float = 0.02, **kw) -> None:
        super().__init__(maps, **kw)
        self.delay = delay

    def _play(self, node, level, usage=None):
        import time

        time.sleep(self.delay)
        return super()._play(node, level, usage)


class BrokenToyTask(ToyTask):
    """An episode that raises (a bug in a task, not a fault of the cluster)."""

    def run(self, node, level):
        raise ValueError(f"level {level} is broken")
