scenario: bad-syntax
duration: [10, 20
world: ../worlds/test-world.yaml
