scenario: link-outage-hold
description: >
  The link drops in both directions for 1.5 s while the operator keeps moving. The avatar holds
  its pose while nothing arrives (stale commands are no commands), takes the operator's pose up
  again smoothly afterwards, and nothing stops.
duration: 15.0
seed: 8
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005, loss: 0.001}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 8.0, offset: [0.15, 0.0, 0.10]}
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 8.0, offset: [0.10, 0.05, 0.10]}
events:
  - {id: outage, at: 5.0, action: link_outage, direction: both, duration: 1.5}
  - {id: settle, at: 6.7, action: mark, duration: 0.1,
     description: "after the outage plus the 100 ms stale timeout and one command"}
criteria:
  - {id: right-holds, type: holds_pose, arm: avatar/right, during: [5.15, 6.5], max_drift: 0.005}
  - {id: left-holds, type: holds_pose, arm: avatar/left, during: [5.15, 6.5], max_drift: 0.005}
  - {id: outage-seen, type: signal, signal: link/up/outage, min: 1, during: outage}
  - {type: tracking, arm: avatar/right, max_error: 0.02, during: [10.0, 15.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
