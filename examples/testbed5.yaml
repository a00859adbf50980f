# A harder testbed (issue 8), beyond the paper's three: a level in the manner of the
# framework's notch generator at its highest setting — mixed walking and flying enemies, gaps,
# pipes with piranhas, cannons, blocks.  The map was made by the generator with the settings of
# examples/generated/notchlike.yaml and seed 1 (`notchlike.yaml@1`), and is kept as a file so
# that the testbed stays the same if the generator changes.  examples/mario.bt does not finish it.
name: testbed-5
map: maps/testbed5.txt
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
