# The family of testbed-3 levels (flying enemies and cliffs): the generator settings examples/testbed3.yaml was
# made with.  One file, many levels: `btc learn examples/generated/testbed3.yaml@100-109`
# learns on seeds 100..109 (the seed below is only the default).
name: testbed3-gen
generate: {seed: 0, length: 200, difficulty: 3, enemies: flying, gaps: true, pipes: false, blocks: true}
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
