scenario: predictive-limit-avoidance-off
description: >
  predictive-limit-avoidance with the predictive avatar model switched off: the baseline that
  shows why it is on. Only the operator arm's own safety is required here; the recording and
  report compare the avatar's joint positions and limit margins with the predictive run.
duration: 12.0
seed: 4
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.2, jitter: 0.002}
controllers:
  operator: {predictive_model: false}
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
