scenario: ft-noise
description: >
  White noise of 2 N (and 0.05 Nm: 2 N at a 2.5 cm lever) standard deviation rides on the
  avatar's right wrist sensor for 1 s while the palm presses on a block. The sensor's 15 Hz low-
  pass and the torque-rate limit keep it from the operator's hand: no jolt, no limit, no stop.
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
      - {t: 0.6, pose: start}
      - {t: 1.3, offset: [0.05, 0.0, 0.0]}
      - {t: 2.3, offset: [0.05, 0.0, -0.02]}    # 2 cm/s down: the palm lands at about 1.7 s
events:
  # A static block under the palm: the palm touches its top about 1 cm below its start height.
  - {id: block, at: 0.0, action: spawn, object: block, shape: box, size: [0.12, 0.16, 0.12],
     mass: 0, xyz: [0.64, -0.25, 0.86]}
  - {id: contact, when: {signal: avatar/right/ft/wrench, component: norm, above: 3.0},
     action: mark, description: the palm touches the block}
  - {id: noisy, at: 2.4, action: sensor_fault, sensor: avatar/right/ft, kind: noise,
     value: [2.0, 2.0, 2.0, 0.05, 0.05, 0.05], duration: 1.0}
criteria:
  - {id: felt, type: feedback, side: right, min_force: 2.0, after: contact, within: 0.1}
  - {id: no-jolt, type: signal, signal: operator/right/human/force, component: norm, max: 15.0,
     during: [0.6, 4.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.8, 4.0], description: "2 = teleop: the arm ends teleoperating"}
