# Testbed 2 of the paper (Colledanchise et al., section on the Mario AI experiments):
# walking enemies (goombas, koopas; piranhas in some pipes), no cliffs.
# The map was made by the generator, `generate: {seed: 4, length: 200, difficulty: 2, enemies: walking, gaps: false, pipes: true, blocks: true}`,
# and is kept as a file so that the testbed stays the same if the generator changes.
# examples/mario.bt finishes it (tests/platformer/test_episode.py).
name: testbed-2
map: maps/testbed2.txt
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
