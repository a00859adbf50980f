# The family of testbed-1 levels (no enemies, no cliffs): the generator settings examples/testbed1.yaml was
# made with.  One file, many levels: `btc learn examples/generated/testbed1.yaml@100-109`
# learns on seeds 100..109 (the seed below is only the default).
name: testbed1-gen
generate: {seed: 0, length: 200, difficulty: 1, enemies: none, gaps: false, pipes: true, blocks: true}
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
