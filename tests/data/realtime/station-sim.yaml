scenario: station-sim
description: >
  The all-simulated twin of the station rehearsal (tests/engine_realtime_station_test.cpp),
  which replaces the stations line below by the one `hil emulate --world ... --station avatar`
  prints: the whole avatar station (both arms over FCI, both wrist sensors over RDT, the right
  SVH over its pseudo-terminal, the left SIH over SMP on a Unix socket) served by that process
  and driven by the real drivers in real time. Both avatar arms follow the operator's hands 5 cm
  forward; both hands close with the operator's gloves.
duration: 4.0
seed: 5
world: ../../../fixtures/worlds/bimanual.yaml
stations: {avatar: {arms: {right: sim, left: sim}}}
link: {latency: 0.001}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.5, offset: [0.05, 0.0, 0.0]}
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 0.5, flexion: 0.0}
      - {t: 2.0, flexion: 0.9}
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.5, offset: [0.05, 0.0, 0.0]}
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 0.5, flexion: 0.0}
      - {t: 2.0, flexion: 0.9}
criteria:
  - {id: right-tracks, type: tracking, arm: avatar/right, max_error: 0.02, during: [2.0, 4.0]}
  - {id: left-tracks, type: tracking, arm: avatar/left, max_error: 0.02, during: [2.0, 4.0]}
  - {id: right-closed, type: signal, signal: avatar/right/hand/position, component: max, min: 0.3,
     during: [3.0, 4.0]}
  - {id: left-closed, type: signal, signal: avatar/left/hand/position, component: max, min: 0.3,
     during: [3.0, 4.0]}
  - {id: right-no-stop, type: no_reflex, arm: avatar/right}
  - {id: left-no-stop, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
