scenario: missed-cycles
description: >
  The avatar's right arm controller misses cycles, as an overloaded computer would: a 3 ms
  stall is tolerated; a 50 ms stall stops the arm (FCI's communication constraints), which then
  recovers. A stall of the operator's loop must not jolt the operator.
duration: 20.0
seed: 9
world: fixtures/worlds/bimanual.yaml
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, offset: [0.05, 0.0, 0.05]}
events:
  - {id: short-stall, at: 4.0, action: controller_stall, loop: avatar/right/arm, duration: 0.003}
  - {id: long-stall, at: 8.0, action: controller_stall, loop: avatar/right/arm, duration: 0.05}
  - {id: operator-stall, at: 16.0, action: controller_stall, loop: operator/right/arm, duration: 0.01}
criteria:
  - {id: tolerated, type: no_reflex, arm: avatar/right, during: [4.0, 7.0]}
  - {id: stops, type: reflex, arm: avatar/right, after: long-stall, within: 0.1}
  - {id: back, type: recovered, arm: avatar/right, after: long-stall, within: 8.0}
  - {id: operator-calm, type: signal, signal: operator/right/human/force, component: norm,
     max: 15.0, during: [16.0, 17.0]}
  - {type: within_limits, arm: all}
