scenario: avatar-real
description: >
  avatar-sim.yaml with the whole avatar station behind real drivers, run with --emulate in real
  time (tests/engine_realtime_threads_test.cpp): both arms fci:// over the libfranka stand-in
  (each self-clocked on its own thread), both wrist sensors hexe:// against RDT emulators over
  loopback UDP, the left hand (SIH) smp+can:// against the SMP emulator over a socket pair, the
  right hand (SVH) svh:// against the SVH emulator on a pseudo-terminal (the path is the
  emulator's), all backed by the same world. Both avatar arms follow the operator's hands 5 cm forward and back, both hands
  close and open with the operator's gloves.
duration: 8.0
seed: 11
world: ../../../fixtures/worlds/bimanual.yaml
stations:
  avatar:
    arms: {left: "fci://127.0.0.3", right: "fci://127.0.0.2"}
    ft: {left: "hexe://127.0.0.1:30173", right: "hexe://127.0.0.1:30172"}
    hands: {left: "smp+can://can0?module=12", right: "svh:///dev/ttyUSB0"}
calibration:
  avatar: {left: ../../../fixtures/calibration/avatar-left.yaml,
           right: ../../../fixtures/calibration/avatar-right.yaml}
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
