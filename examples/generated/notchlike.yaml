# A harder family in the manner of the framework's notch generator at its higher settings:
# mixed walking and flying enemies, gaps, pipes with piranhas and cannons, blocks.  The real
# notch/ge/ore/hopper levels (../shared/platformer/levels/) are of this kind; these are ours
# to generate in any number (`btc learn examples/generated/notchlike.yaml@100-109`).
name: notchlike
generate: {seed: 0, length: 200, difficulty: 4, enemies: mixed, gaps: true, pipes: true, blocks: true}
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
