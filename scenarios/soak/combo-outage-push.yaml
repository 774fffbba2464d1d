scenario: combo-outage-push
description: >
  Two faults at once: the link is cut both ways for 1 s and, during the cut, the avatar's right
  palm is pushed down (60 N, 0.2 s). The arm stops in its reflex and recovers on its own
  (recovery needs no link), holds with no command, and fades in once the link is back; the left
  arm holds through the cut.
duration: 3.5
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
  - {id: cut, at: 1.0, action: link_outage, direction: both, duration: 1.0}
  - {id: push, at: 1.3, action: push, body: avatar/right/palm, force: [0, 0, -60], duration: 0.2}
criteria:
  - {id: stops, type: reflex, arm: avatar/right, after: push, within: 0.02}
  - {id: back, type: recovered, arm: avatar/right, after: push, within: 1.5}
  - {id: left-holds, type: holds_pose, arm: avatar/left, during: cut, max_drift: 0.002}
  - {id: left-carries-on, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.3, 3.5], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.3, 3.5], description: "2 = teleop: the arm ends teleoperating"}
