scenario: user-stop-release
description: >
  The external (user) stop of both avatar arms is pressed at 4 s and released at 7 s. While it
  is pressed the arms stay stopped and hold still whatever the operator does; after the release
  they re-initialise and track again.
duration: 16.0
seed: 10
world: fixtures/worlds/bimanual.yaml
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 5.0, offset: [0.10, 0.0, 0.10]}
      - {t: 9.0, offset: [0.0, 0.0, 0.05]}
events:
  - {id: stop, at: 4.0, action: user_stop, arm: all}
  - {id: release, at: 7.0, action: user_release, arm: all}
criteria:
  - {id: stopped, type: signal, signal: avatar/right/arm/mode, min: 5, max: 5, during: [4.05, 6.99],
     description: "5 = user_stopped"}
  - {id: left-stopped, type: signal, signal: avatar/left/arm/mode, min: 5, max: 5, during: [4.05, 6.99]}
  - {type: holds_pose, arm: avatar/right, during: [4.1, 7.0], max_drift: 0.005}
  - {type: tracking, arm: avatar/right, max_error: 0.02, during: [12.0, 16.0]}
  - {type: within_limits, arm: all}
