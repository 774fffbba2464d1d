scenario: bad-unknown-key
duration: 10
world: ../worlds/test-world.yaml
link:
  latency: 0.002
  lose: 0.1
criteria:
  - {type: within_limits, arm: all}
