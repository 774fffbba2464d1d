scenario: link-loss
description: >
  For 1.5 s half of the messages are lost, both ways, while the operator moves: never 20 ms
  without a newer command, so neither arm holds; the right palm tracks, the operator's feedback
  stays calm.
duration: 3.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 3.0, offset: [0.055, 0.0, 0.0]}
events:
  - {id: bad-link, at: 1.0, action: link, direction: both, loss: 0.5,
     duration: 1.5}
criteria:
  - {id: right-no-hold, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 3.0], description: "2 = teleop throughout"}
  - {id: left-no-hold, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 3.0]}
  - {id: tracks, type: tracking, arm: avatar/right, max_error: 0.01, during: bad-link}
  - {id: calm, type: signal, signal: operator/right/human/force, component: norm, max: 10.0,
     during: [0.8, 3.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
