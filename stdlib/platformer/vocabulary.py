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

Beyond the paper, the **derived conditions** (``on_ground``, ``falling``, ``gap_ahead(k)``,
``drop_ahead(k)``, ``wall_ahead(k, h)``, ``block_above``, ``landing_safe``, ``enemy_ahead(k)``,
``enemy_behind``, ``enemy_above``, ``enemy_below``; docs/platformer.md "Derived conditions"),
readable conditions defined on the same feet tile; a level's *perception* (``paper``,
``fieldN``, ``derived``, ``derived+fieldN``) says which conditions its traces hold
(:func:`perception_conditions`, :func:`perceive`).

:class:`PlatformerContext` (what a tree ticks with) and :func:`observe` (the learner's per-tick
trace of all conditions as one int) are defined in ``context.py``, which setup.py compiles with
the engine, and re-exported here.
"""

from __future__ import annotations

from btc.stdlib.platformer.context import (
    DEFAULT_RADIUS,
    DERIVED,
    PlatformerContext,
    observe,
    perceive,
)
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED

from btc.ast import Leaf
from btc.status import SUCCESS, Status
from btc.vocabulary import Vocabulary

__all__ = [
    "vocabulary",
    "ACTION_KEYS",
    "PlatformerContext",
    "receptive_field",
    "derived_conditions",
    "perception_conditions",
    "observe",
    "perceive",
    "DEFAULT_RADIUS",
]

_CELLS = range(-DEFAULT_RADIUS, DEFAULT_RADIUS + 1)

vocabulary = Vocabulary(
    "platformer",
    doc="Mario AI platformer: 5 key actions, the 5x5 receptive field of the paper and the "
    "derived conditions (gap_ahead, wall_ahead, enemy_ahead, ...).",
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


# -- the derived conditions (docs/platformer.md, "Derived conditions") --------------------------
# Each is defined on Mario's feet tile (fx, fy) like the field's cells (dx right, dy up) and the
# tile rule of obstacle(dx, dy); the domains are the instances of the ``derived`` perception.


@vocabulary.condition(inline="{ctx}.on_ground()")
def on_ground(ctx: PlatformerContext) -> bool:
    """Mario stands on the ground (the engine's ``on_ground``: his last move down was blocked)."""
    return ctx.on_ground()


@vocabulary.condition(inline="{ctx}.falling()")
def falling(ctx: PlatformerContext) -> bool:
    """Mario is in the air moving down: not on the ground, and his vertical speed ``ya`` (the
    engine's, y grows downward) is positive."""
    return ctx.falling()


@vocabulary.condition(domains={"k": range(0, 6)}, inline="{ctx}.gap_ahead({k})")
def gap_ahead(ctx: PlatformerContext, k: int) -> bool:
    """Column k ahead has no blocking tile from Mario's feet row down to the bottom of the map:
    walking into it falls out of the level (k = 0: Mario's own column)."""
    return ctx.gap_ahead(k)


@vocabulary.condition(domains={"k": range(1, 4)}, inline="{ctx}.drop_ahead({k})")
def drop_ahead(ctx: PlatformerContext, k: int) -> bool:
    """Column k ahead has ground lower than Mario's: the cells (k, 0) and (k, -1) are open and
    a tile further down blocks (a drop, not a gap)."""
    return ctx.drop_ahead(k)


@vocabulary.condition(
    domains={"k": range(1, 4), "h": range(1, 5)}, inline="{ctx}.wall_ahead({k}, {h})"
)
def wall_ahead(ctx: PlatformerContext, k: int, h: int) -> bool:
    """A wall at least h tiles high k columns ahead: the cells (k, 0) .. (k, h - 1) all block."""
    return ctx.wall_ahead(k, h)


@vocabulary.condition(inline="{ctx}.block_above()")
def block_above(ctx: PlatformerContext) -> bool:
    """A blocking tile 2 to 4 rows above Mario's feet in his column (a jump bumps it)."""
    return ctx.block_above()


@vocabulary.condition(inline="{ctx}.landing_safe()")
def landing_safe(ctx: PlatformerContext) -> bool:
    """Neither column 4 nor 5 ahead is a gap: a full jump started walking right lands on ground
    there (it lands 4.2 to 5.4 tiles ahead)."""
    return ctx.landing_safe()


@vocabulary.condition(domains={"k": range(1, 5)}, inline="{ctx}.enemy_ahead({k})")
def enemy_ahead(ctx: PlatformerContext, k: int) -> bool:
    """An enemy in one of the cells (1..k, 0..1): within k columns ahead, at Mario's height."""
    return ctx.enemy_ahead(k)


@vocabulary.condition(inline="{ctx}.enemy_behind()")
def enemy_behind(ctx: PlatformerContext) -> bool:
    """An enemy in one of the cells (-2..-1, 0..1): just behind Mario, at his height."""
    return ctx.enemy_behind()


@vocabulary.condition(inline="{ctx}.enemy_above()")
def enemy_above(ctx: PlatformerContext) -> bool:
    """An enemy in one of the cells (-1..2, 2..4): over Mario's head."""
    return ctx.enemy_above()


@vocabulary.condition(inline="{ctx}.enemy_below()")
def enemy_below(ctx: PlatformerContext) -> bool:
    """An enemy in one of the cells (-1..2, -3..-1): below Mario's feet (one to stomp)."""
    return ctx.enemy_below()


def derived_conditions() -> tuple[Leaf, ...]:
    """The derived conditions, in the order of ``PlatformerContext.derived()``'s bits."""
    return tuple(Leaf(name, args) for name, args in DERIVED)


def perception_conditions(radius: int, derived: bool) -> tuple[Leaf, ...]:
    """The conditions of a perception, in trace-bit order (:func:`perceive`): the receptive
    field of ``radius`` with ``can_jump`` and ``can_shoot`` (radius -1: those two alone), then
    the derived conditions when ``derived``."""
    base = receptive_field(radius) if radius >= 0 else (Leaf("can_jump", ()), Leaf("can_shoot", ()))
    return (*base, *derived_conditions()) if derived else base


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
