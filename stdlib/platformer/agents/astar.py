"""A planning agent: A* over key combinations with the forward model.

A port of Robin Baumgarten's A* agent, the winner of the 2009 Mario AI competition, as the
Mario AI Framework ships it (``src/agents/robinBaumgarten/{AStarTree,SearchNode,Helper}.java``),
with one deliberate change: the search is bounded by a **node budget** (world simulations per
tick) instead of the Java agent's 40 ms of wall-clock time, so a run is the same on every
machine and every run.

The search, as in the Java agent:

- A node is a key combination held for ``repetitions`` (2) ticks after its parent's state.
  Its state is computed lazily: a node enters the open list with an *estimated* cost, and when
  it is picked its parent's world is copied (``World.__deepcopy__``, the forward model) and
  stepped; a node that turns out worse than estimated by more than 0.1 goes back into the list.
- Cost: the time Mario would still need to reach x = 100000 px at his top speed
  (``calc_remaining_time``, from his x and horizontal speed), plus ``damage * (1e6 - 100 *
  depth)`` for getting hurt (1), dying (2) or falling out of the level (5); the open list is
  ordered by ``cost + 0.9 * ticks elapsed`` (a slight bias to the furthest positions).
- Children: 10 of the 32 combinations (right / left, with or without speed, with or without
  jump; jump and speed-jump in place), the jumping ones only where a jump can start or go on
  (``may_jump`` or ``jump_time > 0``, at the node or its parent).
- **Added here:** ducking once stalled.  When the real Mario's best x has not grown for
  ``duck_after`` (50) ticks, an 11th child, DOWN alone, is added where Mario is large and on
  the ground, so that he can slide under a passage one tile high (original/lvl-2), until he
  gets further than before.  Ducking at any time lured the search on ore/lvl-1 into a pocket a
  large Mario cannot leave; only when stalled, an episode that never stalls is the Java
  agent's.
- **Added here:** a large Mario with his head inside solid tiles (standing up, or at rest
  ducked, under a passage one tile high) can never move again: counted as dead (2), not
  expanded.
- **Added here:** a Mario fallen below the map's bottom row is counted as dead at once (the
  Java agent waits for the engine's LOSE, ~2 ticks later, searching the fall on meanwhile).
- **Added here:** a node that wins the level costs (almost) nothing: the Java cost reads a
  win's clamped x and zeroed speed as further from the goal than a fast node short of the exit
  (docs/agents.md).
- Visited states: a state within 2 px in x and y and 0–4 ticks after an expanded one costs a
  1500 penalty (the Java linear list, kept here in a grid of 1-px cells).
- Re-planning: every ``plan_ahead`` (2) ticks the best plan so far is extracted, the real world
  is simulated ``plan_ahead`` ticks ahead along it, and a new search starts from there; the
  search goes on between re-plannings, ``budget`` simulations per tick, and stops early once the
  best node is ``max_right`` (176) px ahead of the search's start.

Ties in the open list are broken by insertion order (the Java agent takes the first of equal
costs), which makes the whole agent a deterministic function of the level and the budget.
"""

from __future__ import annotations

import heapq
from typing import Any

from btc.stdlib.platformer.engine import (
    DOWN,
    GAME_LOSE,
    GAME_RUNNING,
    GAME_WIN,
    JUMP,
    LEFT,
    RIGHT,
    SPEED,
)

__all__ = ["AStarAgent", "DEFAULT_BUDGET", "DEFAULT_DUCK_AFTER"]

#: Simulated nodes per tick.  Chosen with bench/planner.py (bench/README.md, "Planning agent"):
#: 200 won 5 of the 14 sample levels it was tried on, 1000 wins 14 of 16 at 151 ticks/s of play.
DEFAULT_BUDGET = 1000

#: Ticks without progress (the real Mario's best x) after which the search may also duck.
#: About three times the time a plan needs to cross the search's horizon (176 px at top speed:
#: 16 ticks), so the Java agent's ten actions have had several full re-plannings to find a way.
DEFAULT_DUCK_AFTER = 50

_VISITED_PENALTY = 1500.0  # Helper.visitedListPenalty
_MAX_SPEED = 10.9090909  # Helper.maxMarioSpeed: px/tick at full run (0.6 * 2 / (1 - 0.89))
_DAMAGE_COST = 1000000.0  # SearchNode.simulatePos
_DEPTH_DISCOUNT = 100.0
_ELAPSED_WEIGHT = 0.90  # AStarTree.pickBestPos
_WORSE_MARGIN = 0.1  # AStarTree.search: "not as good as anticipated"
_POW = 0.89**1001  # maxForwardMovement(speed, 1000): 0.89 ** (ticks + 1)

# Helper.createPossibleActions, in its order: (keys, needs a possible jump)
_ACTIONS = (
    (JUMP, True),
    (JUMP | SPEED, True),
    (RIGHT | SPEED, False),
    (RIGHT | JUMP | SPEED, True),
    (RIGHT, False),
    (RIGHT | JUMP, True),
    (LEFT, False),
    (LEFT | JUMP, True),
    (LEFT | SPEED, False),
    (LEFT | JUMP | SPEED, True),
)


#: The cost of a node that wins the level (positive: ``cost()`` reads 0 as "not simulated").
_WIN_COST = 1e-6


def _calc_remaining_time(x: float, xa: float) -> float:
    """SearchNode.calcRemainingTime: ticks to reach x = 100000 at top speed, less 1000."""
    forward = (
        99.17355373 * _POW
        - 9.090909091 * xa * _POW
        + 10.90909091 * 1000
        - 88.26446282
        + 9.090909091 * xa
    )
    return (100000.0 - (forward + x)) / _MAX_SPEED - 1000.0


def _head_stuck(world: Any) -> bool:
    """A large Mario under a passage one tile high who stood up in it, or stopped ducking in
    it: standing, his head is inside solid tiles on both sides, so he can neither move nor
    rise; ducked and at rest, he cannot move (ducking ignores LEFT and RIGHT) and standing up
    is the first case.  Either way he never moves again (short of being hurt small)."""
    mario = world.mario
    if not mario.is_large or (mario.ducking and (mario.xa != 0.0 or not mario.on_ground)):
        return False
    level = world.level
    yt = int((mario.y - 24) / 16)  # the head's row when standing
    w = mario.width
    return level.is_blocking(int((mario.x - w) / 16), yt, 0.0, -1.0) and level.is_blocking(
        int((mario.x + w) / 16), yt, 0.0, -1.0
    )


def _estimate_forward(xa: float, keys: int, ticks: int) -> tuple[float, float]:
    """Helper.estimateMaximumForwardMovement: (distance, speed) holding ``keys`` on flat ground."""
    run = 1.2 if keys & SPEED else 0.6
    direction = 1 if keys & RIGHT else -1 if keys & LEFT else 0
    # Java tests LEFT then RIGHT: RIGHT wins when both are held.
    dist = 0.0
    for _ in range(ticks):
        xa += run * direction
        dist += xa
        xa *= 0.89
    return dist, xa


class _Node:
    __slots__ = (
        "parent",
        "keys",
        "repetitions",
        "world",
        "elapsed",
        "depth",
        "estimated",
        "remaining",
        "hurt",
        "in_visited",
        "x",
        "base",
        "doomed",
    )

    def __init__(self, parent: _Node | None, keys: int, repetitions: int) -> None:
        self.parent = parent
        self.keys = keys
        self.repetitions = repetitions
        self.world: Any = None
        self.remaining = 0.0
        self.hurt = False
        self.in_visited = False
        self.x = 0.0
        self.base = 0.0  # the cost of the simulated state, without the visited penalty
        self.doomed = False  # fallen below the map
        if parent is not None:
            pw = parent.world
            dist, speed = _estimate_forward(pw.mario.xa, keys, repetitions)
            self.estimated = _calc_remaining_time(pw.mario.x + dist, speed)
            self.depth = parent.depth + 1
            self.elapsed = parent.elapsed + repetitions
        else:
            self.estimated = 0.0
            self.depth = 0
            self.elapsed = 0

    def cost(self) -> float:
        """SearchNode.getRemainingTime."""
        return self.remaining if self.remaining > 0 else self.estimated

    def simulate(self) -> bool:
        """SearchNode.simulatePos: play the node from a copy of its parent's world.

        The Java agent simulates a node again each time it is picked; the engine being
        deterministic, the second simulation is the first one's state, so it is kept instead
        (``False``: nothing new was simulated)."""
        if self.world is not None:
            remaining = self.base
            if self.in_visited and self.world.status != GAME_WIN:
                remaining += _VISITED_PENALTY
            self.remaining = remaining
            return False
        parent = self.parent
        assert parent is not None
        before = parent.world
        world = before.__deepcopy__({})
        keys = self.keys
        for _ in range(self.repetitions):
            world.step(keys)
        self.world = world
        mario = world.mario
        damage = 0
        if before.mario.mode > mario.mode:
            damage += 1
        if world.status == GAME_LOSE:
            damage += 5 if mario.y > world.height * 16 - 20 else 2
        elif mario.y > world.height * 16:
            # Not in the Java agent: below the bottom row nothing can hold Mario (rows outside
            # the map are empty), so the fall is counted as the death it will be ~2 ticks
            # later, and the branch is not searched on.
            damage += 5
            self.doomed = True
        elif _head_stuck(world):
            # Not in the Java agent (which never ducks): stuck for good, a dead end as a death.
            damage += 2
            self.doomed = True
        remaining = _calc_remaining_time(mario.x, mario.xa)
        if damage:
            remaining += damage * (_DAMAGE_COST - _DEPTH_DISCOUNT * self.depth)
        if world.status == GAME_WIN:
            # Not in the Java agent: a win clamps x to the exit and zeroes xa, so by the cost
            # alone a node still running at speed short of the exit looked closer (its xa
            # counts as distance still to come), and the search could walk back and forth in
            # front of the flag (original/lvl-9). Winning is the goal: nothing costs less
            # (not even a visited state's penalty applies).
            remaining = _WIN_COST
        self.base = remaining
        if self.in_visited and world.status != GAME_WIN:
            remaining += _VISITED_PENALTY
        self.remaining = remaining
        self.hurt = damage != 0
        self.x = mario.x
        return True

    def can_jump_higher(self, check_parent: bool) -> bool:
        """Helper.canJumpHigher."""
        parent = self.parent
        if check_parent and parent is not None and parent.can_jump_higher(False):
            return True
        mario = self.world.mario
        return mario.may_jump or mario.jump_time > 0

    def children(self, duck: bool = False) -> list[_Node]:
        """SearchNode.generateChildren: none once the game is over; with ``duck`` also DOWN
        alone where Mario is large and on the ground."""
        if self.world.status != GAME_RUNNING or self.doomed:
            return []
        jump = self.can_jump_higher(True)
        reps = self.repetitions
        out = [_Node(self, keys, reps) for keys, needs in _ACTIONS if jump or not needs]
        if duck:
            mario = self.world.mario
            if mario.is_large and mario.on_ground:
                # Ducking ignores LEFT and RIGHT: Mario slides on his momentum, 12 px high.
                out.append(_Node(self, DOWN, reps))
        return out


class AStarAgent:
    """The planning agent: ``agent(ctx)`` sets ``ctx.keys`` for the world's current tick.

    ``budget`` is the number of node simulations per tick (each copies a world and plays
    ``repetitions`` ticks); ``plan_ahead`` how many ticks a plan is followed before re-planning.
    ``nodes`` counts the simulations of the episode so far (bench/planner.py reports it).

    ``duck_after``: once the real Mario's best x has not grown for that many ticks, the search
    also tries ducking (DOWN alone, for a large Mario on the ground), until he gets further
    than before; ``None`` never ducks (the Java agent's ten actions only).
    """

    def __init__(
        self,
        budget: int = DEFAULT_BUDGET,
        *,
        plan_ahead: int = 2,
        repetitions: int = 2,
        max_right: float = 176.0,
        duck_after: int | None = DEFAULT_DUCK_AFTER,
    ) -> None:
        if budget < 1:
            raise ValueError("the node budget must be at least 1")
        if duck_after is not None and duck_after < 0:
            raise ValueError("duck_after must be at least 0 (or None: never duck)")
        self.budget = budget
        self.plan_ahead = plan_ahead
        self.repetitions = repetitions
        self.max_right = max_right
        self.duck_after = duck_after
        self.reset()

    def reset(self) -> None:
        """Forget the plan and the search (a new episode)."""
        self.plan: list[int] = []
        self.ticks_before_replanning = 0
        self.best: _Node | None = None
        self.furthest: _Node | None = None
        self.pool: list[tuple[float, int, _Node]] = []
        self.counter = 0
        self.visited: dict[tuple[int, int], list[int]] = {}
        self.start_x = 0.0
        self.nodes = 0
        self.best_x = float("-inf")  # the real Mario's best x in this episode ...
        self.best_tick = 0  # ... and the world's tick when he got there
        self.duck = False  # the search may duck (stalled for duck_after ticks)

    # -- the agent -----------------------------------------------------------------------------

    def __call__(self, ctx: Any) -> None:
        ctx.keys = self.act(ctx.world)

    def act(self, world: Any) -> int:
        """AStarTree.optimise: the keys for this tick; ``world`` is not changed."""
        if world.status != GAME_RUNNING:
            return 0
        x = world.mario.x
        if x > self.best_x:
            self.best_x = x
            self.best_tick = world.tick
        duck_after = self.duck_after
        self.duck = duck_after is not None and world.tick - self.best_tick >= duck_after
        self.ticks_before_replanning -= 1
        if self.ticks_before_replanning <= 0 or not self.plan:
            self.plan = self._extract_plan()
            ahead = min(self.plan_ahead, len(self.plan))
            model = world.__deepcopy__({})
            for i in range(ahead):
                model.step(self.plan[i])
            if model.status == GAME_LOSE:
                # The plan runs into death within plan_ahead ticks: search from now instead.
                model = world.__deepcopy__({})
            self._start_search(model)
            self.ticks_before_replanning = ahead
        self._search(self.budget)
        return self.plan.pop(0) if self.plan else 0

    def advise(self, world: Any) -> int:
        """The keys the planner would press in ``world`` now, from a search of its own (at
        most ``budget`` simulations, started from a copy of ``world``: the world is not
        changed): the teacher's answer for a state someone else's play reached (DAgger,
        ``btc learn --dagger``).  Forgets any episode in progress (as :meth:`reset`)."""
        self.reset()
        if world.status != GAME_RUNNING:
            return 0
        self._start_search(world.__deepcopy__({}))
        self._search(self.budget)
        plan = self._extract_plan()
        return plan[0] if plan else 0

    # -- the search ----------------------------------------------------------------------------

    def _push(self, node: _Node) -> None:
        self.counter += 1
        heapq.heappush(
            self.pool, (node.cost() + node.elapsed * _ELAPSED_WEIGHT, self.counter, node)
        )

    def _start_search(self, world: Any) -> None:
        root = _Node(None, 0, self.repetitions)
        root.world = world
        root.estimated = _calc_remaining_time(world.mario.x, 0.0)
        root.x = world.mario.x
        self.pool = []
        self.visited = {}
        for child in root.children(self.duck):
            self._push(child)
        self.start_x = world.mario.x
        self.best = root
        self.furthest = root

    def _search(self, budget: int) -> None:
        """AStarTree.search, ``budget`` simulations at most."""
        best = self.best
        furthest = self.furthest
        assert best is not None and furthest is not None
        current = best
        good = False
        pool = self.pool
        max_right = self.max_right
        start_x = self.start_x
        duck = self.duck
        spent = 0
        while pool and (best.x - start_x < max_right or not good) and spent < budget:
            current = heapq.heappop(pool)[2]
            good = False
            if current.simulate():
                spent += 1
            real = current.remaining
            if real < 0:
                continue
            cx = int(current.x)
            cy = int(current.world.mario.y)
            won = current.world.status == GAME_WIN
            if not current.in_visited and not won and self._is_visited(cx, cy, current.elapsed):
                real += _VISITED_PENALTY
                current.in_visited = True
                current.remaining = real
                current.estimated = real
                self._push(current)
            elif real - current.estimated > _WORSE_MARGIN:
                current.estimated = real
                self._push(current)
            else:
                good = True
                self._visit(cx, cy, current.elapsed)
                for child in current.children(duck):
                    self._push(child)
            if good:
                if best.cost() > current.cost():
                    best = current
                if current.x > furthest.x:
                    furthest = current
        self.nodes += spent
        if current.x - start_x < max_right and furthest.x > best.x + 20:
            best = furthest  # could not plan to the end of the screen: take the furthest
        self.best = best
        self.furthest = furthest

    def _extract_plan(self) -> list[int]:
        """AStarTree.extractPlan: the keys from the search's root to its best node."""
        node = self.best
        if node is None:
            return [RIGHT | SPEED] * 10  # no search yet: run right
        plan: list[int] = []
        while node.parent is not None:
            plan.extend([node.keys] * node.repetitions)
            node = node.parent
        plan.reverse()
        return plan

    def _visit(self, x: int, y: int, t: int) -> None:
        self.visited.setdefault((x, y), []).append(t)

    def _is_visited(self, x: int, y: int, t: int) -> bool:
        """AStarTree.isInVisited: |dx| < 2, |dy| < 2 and 0 <= t - t' < 5."""
        visited = self.visited
        for vx in (x - 1, x, x + 1):
            for vy in (y - 1, y, y + 1):
                times = visited.get((vx, vy))
                if times:
                    for vt in times:
                        if 0 <= t - vt < 5:
                            return True
        return False
