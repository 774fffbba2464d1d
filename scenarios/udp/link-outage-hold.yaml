scenario: udp-link-outage-hold
description: >
  scenarios/safety/link-outage-hold with the stations as two processes in real time, joined by
  authenticated UDP on loopback (link: transport: udp).
  The link drops in both directions for 1.5 s while the operator keeps moving. The avatar holds
  its pose while nothing arrives (a command is stale 20 ms after the last one arrived, and the
  arm holds where it was then), takes the operator's pose up again smoothly afterwards, and
  nothing stops.
duration: 15.0
seed: 8
world: fixtures/worlds/bimanual.yaml
link: {transport: udp, latency: 0.002, jitter: 0.0005, loss: 0.001}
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
criteria:
  - {id: right-holds, type: holds_pose, arm: avatar/right, during: outage, max_drift: 0.005,
     description: "from the cut, the 20 ms until it is noticed included"}
  - {id: left-holds, type: holds_pose, arm: avatar/left, during: outage, max_drift: 0.005}
  - {id: outage-seen, type: signal, signal: link/up/outage, min: 1, during: outage}
  - {type: tracking, arm: avatar/right, max_error: 0.02, during: [10.0, 15.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
