scenario: push-fci
description: >
  push-sim.yaml with the avatar right arm behind the FCI driver over the libfranka stand-in
  (self-clocked, its own thread) and its wrist sensor behind the RDT driver, both against
  emulators of the same world (run with --emulate, in real time). The avatar's
  right hand is pushed down hard while the operator holds still; the arm stops in a reflex,
  recovers, re-initialises and tracks again.
duration: 10.0
seed: 7
world: ../../../fixtures/worlds/bimanual.yaml
stations:
  avatar:
    arms: {right: "fci://127.0.0.2"}
    ft: {right: "hexe://127.0.0.1:30171"}
    hands: {right: none}
calibration: {avatar: {right: ../../../fixtures/calibration/avatar-right.yaml}}
link: {latency: 0.002, jitter: 0.0005}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 2.0, offset: [0.05, 0.0, 0.0]}
events:
  - {id: push, at: 3.0, action: push, body: avatar/right/palm, force: [0, 0, -60], duration: 0.2}
  - id: reflex-seen
    description: the arm's own reflex, seen by condition (as a person's push on a real arm)
    when: {signal: avatar/right/arm/mode, component: 0, above: 3.5}
    action: mark
criteria:
  - {id: stops, type: reflex, arm: avatar/right, after: push, within: 0.02}
  - {id: seen, type: reflex, arm: avatar/right, after: reflex-seen, within: 0.01}
  - {id: back, type: recovered, arm: avatar/right, after: push, within: 5.0}
  - {id: tracks-before, type: tracking, arm: avatar/right, max_error: 0.02, during: [2.5, 3.0]}
  - {id: tracks-again, type: tracking, arm: avatar/right, max_error: 0.02, during: [9.0, 10.0]}
  - {id: left-unaffected, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
