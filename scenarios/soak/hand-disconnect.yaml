scenario: hand-disconnect
description: >
  The avatar's right hand (SVH) disconnects for 0.4 s while it holds a can and the glove's
  middle-finger brake is engaged. Without the hand's currents no brake stays engaged (a brake
  the avatar cannot release would trap the finger); when the hand is back the brake engages
  again, and the hand opens with the glove afterwards. The arm carries on.
duration: 3.6
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 0.6, flexion: 0.0}
      - {t: 1.4, flexion: [0.5, 0.9, 0.9, 0.9, 0.9]}
      - {t: 2.6, flexion: [0.5, 0.9, 0.9, 0.9, 0.9]}
      - {t: 3.0, flexion: 0.0}
events:
  # A static can under the right palm and fingers (as glove-brake-contact, without the reach).
  - {id: can, at: 0.0, action: spawn, object: soda_can, shape: cylinder, radius: 0.033,
     length: 0.12, mass: 0.0, xyz: [0.62, -0.25, 0.82]}
  - id: touch
    description: the middle finger's motor current (SVH channel 4) rises at contact
    when: {signal: avatar/right/hand/current, component: 4, above: 0.25}
    action: mark
  - {id: fault, at: 1.8, action: device_fault, device: avatar/right/hand, kind: disconnect,
     duration: 0.4}
  - {id: hand-back, at: 2.2, action: mark}
criteria:
  - {id: brake-on, type: brake, side: right, finger: middle, engaged: true, after: touch,
     within: 0.05}
  - {id: released, type: signal, signal: operator/right/glove/brake, component: max, max: 0,
     during: [1.83, 2.2], description: "every brake released while the hand is gone"}
  - {id: brake-again, type: brake, side: right, finger: middle, engaged: true, after: hand-back,
     within: 0.05}
  - {id: opens, type: signal, signal: avatar/right/hand/position_c, component: max, max: 0.1,
     during: [3.4, 3.6], description: "the hand follows the opened glove again"}
  - {id: arm-carries-on, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 3.6]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
