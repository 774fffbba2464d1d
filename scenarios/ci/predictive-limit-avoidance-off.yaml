scenario: predictive-limit-avoidance-off
description: >
  predictive-limit-avoidance with the predictive avatar model switched off: nothing on the
  operator side warns of the avatar's limits, so the avatar's wrist (joint 5, upper limit
  2.8973 rad) runs into its limit and the arm stops in joint_position_limits_violation. A
  negative control: avatar-safe and avatar-no-stop must fail; the operator arm stays safe.
  The avatar's stale_timeout is 0.5 s: with the default 0.1 s every command, 200 ms old on
  arrival, is stale and the avatar never moves (as in predictive-limit-avoidance itself, whose
  avatar therefore holds still; see the README's scenario list).
duration: 12.0
seed: 4
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.2, jitter: 0.002}
controllers:
  operator: {predictive_model: false}
  avatar: {stale_timeout: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 7.0, offset: [0.10, -0.55, 0.25]}
      - {t: 10.0, offset: [0.0, 0.0, 0.0]}
criteria:
  - {type: within_limits, arm: operator/right}
  - {type: no_reflex, arm: operator/right}
  # The avatar's joint 5 gets within 10 deg (t_p) of its upper limit: its limit zone.
  - {id: avatar-limit-zone, type: signal, signal: avatar/right/arm/q, component: 4, reaches: 2.7228}
  - {id: avatar-safe, type: within_limits, arm: avatar/right}
  - {id: avatar-no-stop, type: no_reflex, arm: avatar/right}
expect: {fail: [avatar-safe, avatar-no-stop]}
