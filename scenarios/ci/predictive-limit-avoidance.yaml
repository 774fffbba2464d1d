scenario: predictive-limit-avoidance
description: >
  200 ms one-way latency. The operator drives the right hand toward a pose the avatar arm cannot
  reach without crossing a joint limit; the operator controller's predictive avatar model
  (tau_la) resists on the operator side before the delayed avatar gets there.
duration: 12.0
seed: 4
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.2, jitter: 0.002}
controllers:
  operator: {predictive_model: true}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 7.0, offset: [0.10, -0.55, 0.25]}
      - {t: 10.0, offset: [0.0, 0.0, 0.0]}
criteria:
  - {id: avatar-safe, type: within_limits, arm: avatar/right}
  - {type: within_limits, arm: operator/right}
  - {type: no_reflex, arm: all}
