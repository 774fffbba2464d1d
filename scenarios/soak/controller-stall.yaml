scenario: controller-stall
description: >
  The avatar's right arm loop misses cycles, as an overloaded computer would: a 3 ms stall is
  tolerated, a 50 ms stall stops the arm (FCI's 20 missed commands), which recovers and
  teleoperates again. A 10 ms stall of the operator's right loop does not jolt the operator.
duration: 4.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 3.0, offset: [0.05, 0.0, 0.0]}
events:
  - {id: short-stall, at: 1.0, action: controller_stall, loop: avatar/right/arm, duration: 0.003}
  - {id: operator-stall, at: 1.2, action: controller_stall, loop: operator/right/arm,
     duration: 0.01}
  - {id: long-stall, at: 1.5, action: controller_stall, loop: avatar/right/arm, duration: 0.05}
criteria:
  - {id: tolerated, type: no_reflex, arm: avatar/right, during: [1.0, 1.45]}
  - {id: operator-calm, type: signal, signal: operator/right/human/force, component: norm,
     max: 10.0, during: [1.2, 1.5]}
  - {id: stops, type: reflex, arm: avatar/right, after: long-stall, within: 0.06}
  - {id: back, type: recovered, arm: avatar/right, after: long-stall, within: 2.2}
  - {id: operator-carries-on, type: no_reflex, arm: operator/right}
  - {id: left-carries-on, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
