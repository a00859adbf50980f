"""The platformer's commands: ``btc run`` (:mod:`.run`) and ``btc play`` (:mod:`.play`).

``btc.cli`` finds them by name (DESIGN.md: the core knows the standard library only through
registry strings); they use its exit codes and message heads (:mod:`btc.cli.common`).
"""
