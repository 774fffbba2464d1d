scenario: combo-latency-arm-stall
description: >
  Two faults at once: the link runs 150 ms late both ways and the avatar's right arm stalls for
  0.1 s. FCI stops the arm, which recovers and teleoperates again on the late link; latency
  alone never holds it.
duration: 4.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.15, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 3.0, offset: [0.05, 0.0, 0.0]}
events:
  - {id: fault, at: 1.2, action: device_fault, device: avatar/right/arm, kind: stall, duration: 0.1}
criteria:
  - {id: teleop-before, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 1.2]}
  - {id: stops, type: reflex, arm: avatar/right, after: fault, within: 0.11}
  - {id: back, type: recovered, arm: avatar/right, after: fault, within: 2.5}
  - {id: left-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 4.0]}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
