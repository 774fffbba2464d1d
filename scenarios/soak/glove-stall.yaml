scenario: glove-stall
description: >
  The operator's right glove stalls (it answers with its last angles and swallows the brake
  commands) for 0.6 s while the operator closes the hand. No new hand command comes from it, so
  the avatar hand stays open as it was: it never closes on a reading it cannot trust. When the
  glove is back the avatar hand closes to the glove's flexion. The arms carry on.
duration: 3.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 1.1, flexion: 0.0}
      - {t: 1.5, flexion: [0.6, 0.8, 0.8, 0.8, 0.8]}
events:
  - {id: fault, at: 1.0, action: device_fault, device: operator/right/glove, kind: stall,
     duration: 0.6}
criteria:
  - {id: hand-holds, type: signal, signal: avatar/right/hand/position_c, component: max, max: 0.05,
     during: [1.0, 1.6], description: "commanded channels stay open while the glove is gone"}
  - {id: hand-follows-again, type: signal, signal: avatar/right/hand/position_c, component: max,
     min: 0.3, during: [2.4, 3.0]}
  - {id: arms-carry-on, type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [2.8, 3.0], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [2.8, 3.0], description: "2 = teleop: the arm ends teleoperating"}
