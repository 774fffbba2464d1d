scenario: hand-stall
description: >
  The avatar's right hand (SVH) stalls for 0.4 s while it holds a can: it answers with its last
  state and swallows commands, which the station cannot tell from a hand holding still (its
  state carries no sequence number; a real SVH's driver reports it disconnected after 100 ms
  without a reply). The brakes follow the frozen currents, which is safe since a brake only
  resists closing; the operator opens the hand after the stall and the hand follows. The arm
  carries on.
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
  - {id: fault, at: 1.8, action: device_fault, device: avatar/right/hand, kind: stall,
     duration: 0.4}
criteria:
  - {id: brake-on, type: brake, side: right, finger: middle, engaged: true, after: touch,
     within: 0.05}
  - {id: opens, type: signal, signal: avatar/right/hand/position_c, component: max, max: 0.1,
     during: [3.4, 3.6], description: "the hand follows the opened glove again"}
  - {id: brake-off, type: signal, signal: operator/right/glove/brake, component: max, max: 0,
     during: [3.4, 3.6], description: "no brake left engaged once the hand is open"}
  - {id: arm-carries-on, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 3.6]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
