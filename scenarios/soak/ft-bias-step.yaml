scenario: ft-bias-step
description: >
  A 10 N bias steps onto the avatar's right wrist sensor for 0.6 s while the operator holds
  still in free space. It cannot be told from a real force, so the operator feels it: within the
  torque-rate limit (no step), without a jolt, and it is gone again within 0.2 s of the bias's
  end.
duration: 3.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
events:
  - {id: bias, at: 1.5, action: sensor_fault, sensor: avatar/right/ft, kind: bias,
     value: [0.0, 0.0, 10.0, 0.0, 0.0, 0.0], duration: 0.6}
  - {id: bias-over, at: 2.1, action: mark}
criteria:
  - {id: rendered, type: feedback, side: right, min_force: 5.0, after: bias, within: 0.1}
  - {id: no-jolt, type: signal, signal: operator/right/human/force, component: norm, max: 15.0,
     during: [0.6, 3.0]}
  - {id: gone-again, type: signal, signal: operator/right/ctrl/tau_h, component: norm, max: 1.0,
     during: [2.3, 3.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [2.8, 3.0], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [2.8, 3.0], description: "2 = teleop: the arm ends teleoperating"}
