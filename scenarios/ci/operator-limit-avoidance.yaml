scenario: operator-limit-avoidance
description: >
  The operator's right hand pulls back toward the body, beyond where the operator arm's elbow
  (joint 4, lower limit -3.0718 rad) can fold. The limit avoidance tau_lo pushes the elbow away
  from its limit (a positive torque on joint 4) and alpha takes the commanded force out near
  it: the elbow stops short of the limit, no limit is crossed and the operator arm never stops.
  Its negative control, operator-limit-avoidance-off, runs the same with tau_lo switched off.
duration: 10.0
seed: 3
world: fixtures/worlds/bimanual.yaml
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
