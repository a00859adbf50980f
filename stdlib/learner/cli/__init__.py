"""The learner's commands: ``btc learn`` (:mod:`.learn`) and ``btc plot`` (:mod:`.plot`).

``btc.cli`` finds them by name (DESIGN.md: the core knows the standard library only through
registry strings); they use its exit codes and message heads (:mod:`btc.cli.common`).
"""
