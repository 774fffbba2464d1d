scenario: operator-effort-gravity-only
description: >
  The paper's operator-effort experiment, baseline: the same reach as operator-effort with the
  F/T-based command switched off (force_gain 0), so the operator arms only compensate gravity
  (and render feedback). The modelled hand then has to drag the arms' inertia and damping
  itself: the effort it needs is about 1.5 times that of operator-effort (the simulated arm has
  no joint friction; on the real arm the difference is larger). Compare the two runs'
  operator/*/human/force (README, "Scenario sets").
duration: 12.0
seed: 7
world: fixtures/worlds/bimanual.yaml
controllers:
  operator: {force_gain: 0.0}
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
  - {id: right-effort-higher, type: signal, signal: operator/right/human/force, component: norm,
     reaches: 1.9, during: [4.0, 12.0],
     description: "without the F/T command the hand must push harder than operator-effort's 1.8 N bound"}
  - {id: left-effort-higher, type: signal, signal: operator/left/human/force, component: norm,
     reaches: 1.9, during: [4.0, 12.0]}
  - {type: no_reflex, arm: all}
