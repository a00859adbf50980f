# Testbed 3 of the paper (Colledanchise et al., section on the Mario AI experiments):
# flying enemies (winged goombas and koopas) and cliffs.
# The map was made by the generator, `generate: {seed: 8, length: 200, difficulty: 3, enemies: flying, gaps: true, pipes: false, blocks: true}`,
# and is kept as a file so that the testbed stays the same if the generator changes.
# examples/mario.bt finishes it (tests/platformer/test_episode.py).
name: testbed-3
map: maps/testbed3.txt
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
