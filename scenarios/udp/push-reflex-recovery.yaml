scenario: udp-push-reflex-recovery
description: >
  scenarios/safety/push-reflex-recovery with the stations as two processes in real time, joined by
  authenticated UDP on loopback (link: transport: udp).
  The avatar's right hand is pushed down hard (60 N for 0.2 s) while the operator holds still.
  The arm must stop in a reflex within 20 ms, recover automatically, re-initialise and track
  again within 8 s; the left arm carries on undisturbed.
duration: 20.0
seed: 7
world: fixtures/worlds/bimanual.yaml
link: {transport: udp, latency: 0.002, jitter: 0.0005, loss: 0.0}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, offset: [0.10, 0.0, 0.0]}
events:
  - id: push
    at: 5.0
    action: push
    body: avatar/right/palm
    force: [0, 0, -60]
    duration: 0.2
criteria:
  - {id: stops, type: reflex, arm: avatar/right, after: push, within: 0.02}
  - {id: back, type: recovered, arm: avatar/right, after: push, within: 8.0}
  - {id: tracks-again, type: tracking, arm: avatar/right, max_error: 0.02, during: [14.0, 20.0]}
  - {id: left-unaffected, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
