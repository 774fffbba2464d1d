# The least a scenario needs; everything else takes its default.
scenario: minimal
duration: 10
world: ../worlds/test-world.yaml
criteria:
  - {type: within_limits, arm: all}
