scenario: operator-limit-avoidance-off
description: >
  Negative control of operator-limit-avoidance: the same pull with the operator arm's own
  limit avoidance (tau_lo, and alpha's scaling) switched off. The elbow then folds into its
  limit and the arm stops; the criteria that show tau_lo at work must fail, the rest hold.
duration: 10.0
seed: 3
world: fixtures/worlds/bimanual.yaml
controllers:
  operator: {limit_avoidance: false}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 7.0, offset: [-0.55, 0.0, 0.0]}   # toward the body: the elbow folds to its limit
      - {t: 9.5, offset: [0.0, 0.0, 0.0]}
    stiffness: 60                              # a gentle pull: a few N while the arm follows
criteria:
  - {id: operator-safe, type: within_limits, arm: operator/right}
  - {id: no-stop, type: no_reflex, arm: operator/right}
  # 50 mrad (2.9 deg) from the limit; with tau_lo the elbow stays about 120 mrad from it.
  - {id: elbow-margin, type: signal, signal: operator/right/arm/q, component: 3, min: -3.0218}
  # tau_lo acts, and pushes joint 4 up, away from its lower limit (d_p below t_p = 10 deg).
  - {id: tau-lo-acts, type: signal, signal: operator/right/ctrl/tau_lo, component: 3, min: 0.0, reaches: 1.0}
  - {type: within_limits, arm: avatar/right}
expect: {fail: [no-stop, elbow-margin, tau-lo-acts]}
