scenario: hands-follow-gloves
description: >
  The operator closes and opens both hands (no object). The SVH (right) and SIH (left) channel
  positions follow the glove flexion through the hand mapping.
duration: 10.0
seed: 6
world: fixtures/worlds/bimanual.yaml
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
