# The family of testbed-2 levels (walking enemies): the generator settings examples/testbed2.yaml was
# made with.  One file, many levels: `btc learn examples/generated/testbed2.yaml@100-109`
# learns on seeds 100..109 (the seed below is only the default).
name: testbed2-gen
generate: {seed: 0, length: 200, difficulty: 2, enemies: walking, gaps: false, pipes: true, blocks: true}
mario: {mode: fire}
time_limit: 3000
observation: {radius: 2}
