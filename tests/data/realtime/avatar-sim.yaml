scenario: avatar-sim
description: >
  The all-simulated twin of avatar-real.yaml (tests/engine_realtime_threads_test.cpp): both
  avatar arms follow the operator's hands 5 cm forward and back, both hands (the right an SVH,
  the left an SIH) close and open with the operator's gloves.
duration: 8.0
seed: 11
world: ../../../fixtures/worlds/bimanual.yaml
link: {latency: 0.001}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 2.0, offset: [0.05, 0.0, 0.0]}
      - {t: 5.0, offset: [0.05, 0.0, 0.0]}
      - {t: 7.0, offset: [0.0, 0.0, 0.0]}
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 1.5, flexion: 0.0}
      - {t: 3.0, flexion: 0.9}
      - {t: 4.5, flexion: 0.9}
      - {t: 6.0, flexion: 0.0}
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 2.0, offset: [0.05, 0.0, 0.0]}
      - {t: 5.0, offset: [0.05, 0.0, 0.0]}
      - {t: 7.0, offset: [0.0, 0.0, 0.0]}
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 1.5, flexion: 0.0}
      - {t: 3.0, flexion: 0.9}
      - {t: 4.5, flexion: 0.9}
      - {t: 6.0, flexion: 0.0}
criteria:
  - {id: right-tracks, type: tracking, arm: avatar/right, max_error: 0.02, during: [2.5, 8.0]}
  - {id: left-tracks, type: tracking, arm: avatar/left, max_error: 0.02, during: [2.5, 8.0]}
  - {id: left-closed, type: signal, signal: avatar/left/hand/position, component: max, min: 0.3,
     during: [3.5, 4.5]}
  - {id: left-open, type: signal, signal: avatar/left/hand/position, component: max, max: 0.1,
     during: [7.5, 8.0]}
  - {id: right-closed, type: signal, signal: avatar/right/hand/position, component: max, min: 0.3,
     during: [3.5, 4.5]}
  - {id: right-open, type: signal, signal: avatar/right/hand/position, component: max, max: 0.1,
     during: [7.5, 8.0]}
  - {id: right-no-stop, type: no_reflex, arm: avatar/right}
  - {id: left-no-stop, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
