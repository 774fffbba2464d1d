scenario: arm-stall
description: >
  The avatar's right arm stalls (it answers with its last state and swallows the commands) for
  0.1 s while the operator moves. The arm gets no command for 20 cycles and FCI stops it
  (communication_constraints_violation); the controller reports the stop, asks for automatic
  recovery, and the arm fades back in and teleoperates. The left arm and the operator's arms
  carry on.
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
  - {id: fault, at: 1.2, action: device_fault, device: avatar/right/arm, kind: stall,
     duration: 0.1}
criteria:
  - {id: stops, type: reflex, arm: avatar/right, after: fault, within: 0.11,
     description: "FCI stops the arm after 20 cycles without a command; seen when it answers"}
  - {id: back, type: recovered, arm: avatar/right, after: fault, within: 2.5}
  - {id: others-carry-on, type: no_reflex, arm: avatar/left}
  - {id: operator-carries-on, type: no_reflex, arm: operator/right}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
