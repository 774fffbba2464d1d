scenario: bad-several
duration: -5
world: ../worlds/no-such-world.yaml
criteria:
  - {type: reflex, arm: avatar/right, after: push, within: 0.02}
