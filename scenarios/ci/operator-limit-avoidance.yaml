scenario: operator-limit-avoidance
description: >
  The operator's right hand pulls far out and to the side, toward the operator arm's joint
  limits. The limit avoidance resists before a limit is reached: no limit is crossed and the
  operator arm never stops.
duration: 10.0
seed: 3
world: fixtures/worlds/bimanual.yaml
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 7.0, offset: [0.35, -0.05, 0.0]}   # beyond the arm's reach: a limit is in the way
      - {t: 9.5, offset: [0.0, 0.0, 0.0]}
    stiffness: 150                             # a firm pull: up to ~40 N at the far point
criteria:
  - {id: operator-safe, type: within_limits, arm: operator/right}
  - {type: no_reflex, arm: operator/right}
  - {type: within_limits, arm: avatar/right}
