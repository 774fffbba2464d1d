scenario: free-space-tracking
description: >
  Both operator hands move through free space (no contact). After the 3 s init fade the avatar
  palms follow the operator's palms closely, nothing stops, no limit is crossed.
duration: 12.0
seed: 1
world: fixtures/worlds/bimanual.yaml
stations:
  operator: {arms: sim, ft: sim, gloves: sim}
  avatar: {arms: sim, ft: sim, hands: sim}
link: {latency: 0.002, jitter: 0.0005, loss: 0.0}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 6.0, offset: [0.15, 0.0, 0.05]}
      - {t: 8.0, offset: [0.15, -0.10, 0.15]}
      - {t: 10.0, offset: [0.0, 0.0, 0.0]}
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 6.5, offset: [0.10, 0.10, 0.10]}
      - {t: 9.0, offset: [0.20, 0.05, -0.05]}
      - {t: 11.0, offset: [0.0, 0.0, 0.0]}
criteria:
  - {id: right-tracks, type: tracking, arm: avatar/right, max_error: 0.02, max_angle: 0.05, during: [4.0, 12.0]}
  - {id: left-tracks, type: tracking, arm: avatar/left, max_error: 0.02, max_angle: 0.05, during: [4.0, 12.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
