scenario: hands-follow-gloves-emulated
description: >
  scenarios/ci/hands-follow-gloves.yaml with both avatar hands behind their real drivers (the left
  SIH over SMP/CAN, the right SVH over its serial protocol) and the right wrist sensor behind the
  HEX-E RDT driver. Run with `hil run --emulate`: the SMP driver talks to five emulated modules
  backed by the simulated SIH, the SVH driver homes and drives nine channels of the simulated SVH
  through a pseudo-terminal, and the channels must follow the gloves as with sim.
duration: 10.0
seed: 6
world: fixtures/worlds/bimanual.yaml
stations:
  avatar: {ft: {right: "hexe://127.0.0.1:30152"}, hands: {left: "smp+can://can0?module=12", right: "svh:///dev/ttyUSB0"}}
calibration: {avatar: {right: fixtures/calibration/avatar-right.yaml}}  # a real sensor needs one
operator:
  right:
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 2.0, flexion: 0.0}
      - {t: 4.0, flexion: [0.6, 0.8, 0.8, 0.8, 0.8]}
      - {t: 6.0, flexion: [0.6, 0.8, 0.8, 0.8, 0.8]}
      - {t: 8.0, flexion: 0.0}
  left:
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 2.0, flexion: 0.0}
      - {t: 4.0, flexion: 0.9}
      - {t: 6.0, flexion: 0.9}
      - {t: 8.0, flexion: 0.0}
criteria:
  - {id: right-closed, type: signal, signal: avatar/right/hand/position, component: max, min: 0.3,
     during: [4.5, 6.0]}
  - {id: right-open, type: signal, signal: avatar/right/hand/position, component: max, max: 0.1,
     during: [9.0, 10.0]}
  - {id: left-closed, type: signal, signal: avatar/left/hand/position, component: max, min: 0.3,
     during: [4.5, 6.0]}
  - {id: left-open, type: signal, signal: avatar/left/hand/position, component: max, max: 0.1,
     during: [9.0, 10.0]}
