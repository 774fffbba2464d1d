scenario: operator-effort
description: >
  Transparency in free space: moving both hands through a reach and back takes little effort
  from the (modelled) operator, i.e. the operator arms carry themselves and the rendered
  feedback is near zero without contact. The bound (1.8 N) is below what the same reach takes
  with gravity compensation only (operator-effort-gravity-only: at least 1.9 N).
duration: 12.0
seed: 7
world: fixtures/worlds/bimanual.yaml
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 7.0, offset: [0.10, 0.0, 0.08]}
      - {t: 10.0, offset: [0.0, 0.0, 0.0]}
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 7.0, offset: [0.10, 0.0, 0.08]}
      - {t: 10.0, offset: [0.0, 0.0, 0.0]}
criteria:
  - {id: right-effort, type: signal, signal: operator/right/human/force, component: norm, max: 1.8,
     during: [4.0, 12.0]}
  - {id: left-effort, type: signal, signal: operator/left/human/force, component: norm, max: 1.8,
     during: [4.0, 12.0]}
  - {type: no_reflex, arm: all}
