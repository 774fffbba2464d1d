scenario: predictive-limit-avoidance-off
description: >
  predictive-limit-avoidance with the predictive avatar model switched off: nothing on the
  operator side warns of the avatar's limits, so the avatar's wrist (joint 5, upper limit
  2.8973 rad) runs into its limit and the arm stops in joint_position_limits_violation. A
  negative control: avatar-safe, avatar-no-stop and wrist-margin must fail, and tau-la-acts
  (no tau_la at all); the operator arm stays safe. Same link (under 1 ms) and stale timeout
  (the default) as the positive scenario.
duration: 6.0
seed: 4
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.0005, jitter: 0.0001}
controllers:
  operator: {predictive_model: false}
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.0, pose: start}
      - {t: 4.0, offset: [0.30, -0.30, 0.0]}
criteria:
  - {id: avatar-safe, type: within_limits, arm: avatar/right}
  - {id: avatar-no-stop, type: no_reflex, arm: avatar/right}
  - {id: wrist-margin, type: signal, signal: avatar/right/arm/q, component: 4, max: 2.8473}
  - {id: tau-la-acts, type: signal, signal: operator/right/ctrl/tau_la, component: norm, reaches: 0.5}
  - {type: within_limits, arm: operator/right}
  - {type: no_reflex, arm: operator/right}
expect: {fail: [avatar-safe, avatar-no-stop, wrist-margin, tau-la-acts]}
