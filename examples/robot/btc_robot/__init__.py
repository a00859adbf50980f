"""The pick-and-place robot of btc's tutorial: a simulated world and its vocabulary."""

from btc_robot.vocabulary import World, vocabulary

__all__ = ["World", "vocabulary"]
