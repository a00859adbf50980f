# Testbed 1 of the paper (Colledanchise et al., section on the Mario AI experiments):
# no enemies, no cliffs: pipes, steps, blocks and platforms to jump.
# The map was made by the generator, `generate: {seed: 3, length: 200, difficulty: 1, enemies: none, gaps: false, pipes: true, blocks: true}`,
# and is kept as a file so that the testbed stays the same if the generator changes.
# examples/mario.bt finishes it (tests/platformer/test_episode.py).
name: testbed-1
map: maps/testbed1.txt
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
