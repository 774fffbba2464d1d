scenario: user-stop
description: >
  The external (user) stop of both avatar arms is pressed at 1.0 s and released at 1.8 s while
  the operator moves. While it is pressed both arms report user_stopped and stay put; after the
  release they fade back in and teleoperate.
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
      - {t: 2.0, offset: [0.05, 0.0, 0.03]}
events:
  - {id: stop, at: 1.0, action: user_stop, arm: all}
  - {id: release, at: 1.8, action: user_release, arm: all}
criteria:
  - {id: right-stopped, type: signal, signal: avatar/right/arm/mode, min: 5, max: 5,
     during: [1.02, 1.79], description: "5 = user_stopped"}
  - {id: left-stopped, type: signal, signal: avatar/left/arm/mode, min: 5, max: 5,
     during: [1.02, 1.79]}
  - {id: right-still, type: holds_pose, arm: avatar/right, during: [1.05, 1.8], max_drift: 0.005}
  - {id: operator-carries-on, type: no_reflex, arm: operator/right}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.3, 3.5], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.3, 3.5], description: "2 = teleop: the arm ends teleoperating"}
