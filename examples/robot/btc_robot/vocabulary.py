"""A pick-and-place robot on a rail, and the vocabulary ``robot`` that drives it.

The world: places on a line (``dock`` at 0, ``bin`` at 3, ``shelf`` at 8), a robot that moves
one unit per tick and spends one unit of battery per unit moved, objects lying at places, and a
clock that counts ticks (``world.clock()``, which ``import timing`` reads).  The context handed
to the tree is the world itself.

Actions that take time are stateful (one object per node of the tree): ``move_to`` remembers
where it is going, ``pick`` how long the gripper has been closing, ``charge`` nothing but its
run; their ``halt`` hooks stop the motor or open the gripper and write it in ``world.log``.
"""

from __future__ import annotations

import btc

PLACES = {"dock": 0, "bin": 3, "shelf": 8}
#: below this the robot must go and charge (battery units)
LOW_BATTERY = 10
#: battery units per tick of charging
CHARGE_RATE = 5


class World:
    """The simulated world; also the tree's context."""

    def __init__(self, battery: int = 20) -> None:
        self.position = 0
        self.battery = battery
        self.holding: str | None = None
        self.objects = {"cup": "shelf"}
        self.time = 0
        self.log: list[str] = []

    def clock(self) -> int:
        return self.time

    def pre_tick(self) -> None:
        """One unit of time passes before each tick (a hook of ``btc tick --context``)."""
        self.time += 1

    def done(self) -> bool:
        """Whether the task is done, the cup in the bin (``btc tick`` stops then)."""
        return self.objects["cup"] == "bin"

    def place(self) -> str | None:
        """The name of the place the robot is at, if any."""
        for name, x in PLACES.items():
            if x == self.position:
                return name
        return None


vocabulary = btc.Vocabulary("robot", doc="a pick-and-place robot on a rail")


@vocabulary.condition
def battery_low(world: World) -> bool:
    return world.battery < LOW_BATTERY


@vocabulary.condition(domains={"thing": ["cup"], "place": list(PLACES)})
def lies_at(world: World, thing: str, place: str) -> bool:
    return world.objects.get(thing) == place


@vocabulary.condition(domains={"thing": ["cup"]})
def holding(world: World, thing: str) -> bool:
    return world.holding == thing


@vocabulary.condition(domains={"place": list(PLACES)})
def at(world: World, place: str) -> bool:
    return world.position == PLACES[place]


@vocabulary.action(domains={"place": list(PLACES)})
class move_to(btc.StatefulAction):
    """Drive to a place, one unit per tick; RUNNING until there."""

    def start(self, world: World, place: str) -> btc.Status:
        self.target = PLACES[place]  # this node's own run: nothing left over from another
        world.log.append(f"go {place}")
        return self.tick(world, place)

    def tick(self, world: World, place: str) -> btc.Status:
        if world.position == self.target:
            return btc.SUCCESS
        if world.battery <= 0:
            return btc.FAILURE
        world.position += 1 if self.target > world.position else -1
        world.battery -= 1
        return btc.SUCCESS if world.position == self.target else btc.RUNNING

    def halt(self, world: World) -> None:
        world.log.append(f"stop at {world.position}")


@vocabulary.action(domains={"thing": ["cup"]})
class pick(btc.StatefulAction):
    """Close the gripper on a thing at the robot's place: two ticks."""

    def start(self, world: World, thing: str) -> btc.Status:
        if world.objects.get(thing) != world.place() or world.holding is not None:
            return btc.FAILURE
        self.closing = 0
        world.log.append(f"grip {thing}")
        return self.tick(world, thing)

    def tick(self, world: World, thing: str) -> btc.Status:
        self.closing += 1
        if self.closing < 2:
            return btc.RUNNING
        world.holding = thing
        world.objects[thing] = "robot"
        return btc.SUCCESS

    def halt(self, world: World) -> None:
        world.log.append("open gripper")


@vocabulary.action
def drop(world: World) -> btc.Status:
    """Put down what the robot holds, at its place (instantaneous: a plain function)."""
    if world.holding is None or world.place() is None:
        return btc.FAILURE
    world.objects[world.holding] = world.place()
    world.log.append(f"drop {world.holding} at {world.place()}")
    world.holding = None
    return btc.SUCCESS


@vocabulary.action
class charge(btc.StatefulAction):
    """Charge at the dock until the battery is full."""

    def start(self, world: World) -> btc.Status:
        if world.place() != "dock":
            return btc.FAILURE
        world.log.append(f"charge from {world.battery}")
        return self.tick(world)

    def tick(self, world: World) -> btc.Status:
        world.battery = min(100, world.battery + CHARGE_RATE)
        return btc.SUCCESS if world.battery >= 100 else btc.RUNNING
