"""The ``platformer`` vocabulary: what a ``.bt`` file says with ``import platformer``.

Actions (DESIGN.md section 6): ``right``, ``left``, ``crouch``, ``shoot``, ``jump`` each press
their key (RIGHT, LEFT, DOWN, SPEED, JUMP) for this tick and return SUCCESS, so
``sequence(jump, right)`` presses both; a key no action pressed is released.

Conditions, the paper's receptive field (MECHANICS.md section 9, "Seed BT paper": binary
enemy/obstacle flags per cell of a 5x5 field, plus can-jump and can-shoot, 52 in all):

- ``enemy(dx, dy)``: an enemy occupies the cell (dx, dy);
- ``obstacle(dx, dy)``: the tile at (dx, dy) blocks (ground, blocks, pipes, cannons...);
- ``can_jump``: pressing JUMP this tick would raise Mario: a jump may start (on the ground with
  JUMP released last tick, the engine's ``may_jump``) **or** a jump in progress can still be
  held higher (``jump_time > 0``, the framework's ``getMarioCanJumpHigher``).  Including the
  second case is our decision: with it, the reactive rule ``sequence(can_jump, jump)`` holds a
  full-height jump, and on landing it releases JUMP for one tick by itself (so the next jump can
  start); with ``may_jump`` alone that rule could only make 1-tick hops (26 px, MECHANICS 2).
- ``can_shoot``: a SPEED press now would throw a fireball: fire mode, fewer than 2 fireballs in
  play and SPEED not held on the last tick (MECHANICS.md section 5).

Cell (0, 0) is Mario's feet tile, the tile containing the point (mario.x, mario.y - 1) (a
sprite's y is the bottom of its box, MECHANICS conventions); dx grows to the right and dy grows
**upward**, so ``obstacle(1, -1)`` is the ground just ahead and ``enemy(1, 0)`` an enemy walking
into Mario.  ``domains`` enumerate the default radius 2; :func:`receptive_field` gives the
conditions of any radius in the order of the trace bits (see :func:`observe`).

:class:`PlatformerContext` (what a tree ticks with) and :func:`observe` (the learner's per-tick
trace of all conditions as one int) are defined in ``context.py``, which setup.py compiles with
the engine, and re-exported here.
"""

from __future__ import annotations

from btc.stdlib.platformer.context import DEFAULT_RADIUS, PlatformerContext, observe
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED

from btc.ast import Leaf
from btc.status import SUCCESS, Status
from btc.vocabulary import Vocabulary

__all__ = [
    "vocabulary",
    "ACTION_KEYS",
    "PlatformerContext",
    "receptive_field",
    "observe",
    "DEFAULT_RADIUS",
]

_CELLS = range(-DEFAULT_RADIUS, DEFAULT_RADIUS + 1)

vocabulary = Vocabulary(
    "platformer",
    doc="Mario AI platformer: 5 key actions and the 5x5 receptive field of the paper.",
)


# -- actions -----------------------------------------------------------------------------------

#: The key each action presses, in the order the learner spells key sets (``PlatformerTask``'s
#: canonical trees): the actions below press exactly these (tests/learner/test_fitness.py).
ACTION_KEYS: dict[str, int] = {
    "right": RIGHT,
    "left": LEFT,
    "crouch": DOWN,
    "shoot": SPEED,
    "jump": JUMP,
}


@vocabulary.action(inline=f"{{ctx}}.press({RIGHT})")
def right(ctx: PlatformerContext) -> Status:
    """Press RIGHT this tick (walk right; 0.6 px/tick^2, MECHANICS 2)."""
    ctx.keys |= RIGHT
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({LEFT})")
def left(ctx: PlatformerContext) -> Status:
    """Press LEFT this tick."""
    ctx.keys |= LEFT
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({DOWN})")
def crouch(ctx: PlatformerContext) -> Status:
    """Press DOWN this tick (ducks a large Mario on the ground, MECHANICS 2)."""
    ctx.keys |= DOWN
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({SPEED})")
def shoot(ctx: PlatformerContext) -> Status:
    """Press SPEED this tick: runs, and throws a fireball on a press in fire mode (MECHANICS 5)."""
    ctx.keys |= SPEED
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({JUMP})")
def jump(ctx: PlatformerContext) -> Status:
    """Press JUMP this tick (starts a jump, or holds one higher, MECHANICS 2)."""
    ctx.keys |= JUMP
    return SUCCESS


# -- conditions --------------------------------------------------------------------------------


@vocabulary.condition(domains={"dx": _CELLS, "dy": _CELLS}, inline="{ctx}.enemy({dx}, {dy})")
def enemy(ctx: PlatformerContext, dx: int, dy: int) -> bool:
    """An enemy is in the cell (dx, dy) from Mario's feet tile (dy grows upward)."""
    return ctx.enemy(dx, dy)


@vocabulary.condition(domains={"dx": _CELLS, "dy": _CELLS}, inline="{ctx}.obstacle({dx}, {dy})")
def obstacle(ctx: PlatformerContext, dx: int, dy: int) -> bool:
    """The tile at (dx, dy) from Mario's feet tile blocks movement (dy grows upward)."""
    return ctx.obstacle(dx, dy)


@vocabulary.condition(inline="{ctx}.can_jump()")
def can_jump(ctx: PlatformerContext) -> bool:
    """JUMP would raise Mario now: a jump may start, or the current one can be held higher."""
    return ctx.can_jump()


@vocabulary.condition(inline="{ctx}.can_shoot()")
def can_shoot(ctx: PlatformerContext) -> bool:
    """SPEED would throw a fireball now: fire mode, < 2 fireballs, SPEED released last tick."""
    return ctx.can_shoot()


# -- the receptive field -----------------------------------------------------------------------


def receptive_field(radius: int = DEFAULT_RADIUS) -> tuple[Leaf, ...]:
    """The conditions a tree observes at ``radius``, in trace-bit order.

    Bit i of an :func:`observe` mask is ``receptive_field(radius)[i]``: first the
    ``(2r+1)**2`` enemy cells, then the obstacle cells, each read like the map (rows from the top,
    dy = r down to -r; in a row dx = -r to r), then ``can_jump`` and ``can_shoot``.
    """
    cells = _cells(radius)
    return (
        *(Leaf("enemy", cell) for cell in cells),
        *(Leaf("obstacle", cell) for cell in cells),
        Leaf("can_jump", ()),
        Leaf("can_shoot", ()),
    )


def _cells(radius: int) -> list[tuple[int, int]]:
    return [(dx, dy) for dy in range(radius, -radius - 1, -1) for dx in range(-radius, radius + 1)]
