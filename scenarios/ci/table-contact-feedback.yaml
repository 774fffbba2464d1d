scenario: table-contact-feedback
description: >
  The right hand moves down and presses on a block on the table. The avatar's wrist sensor
  measures the contact and the operator feels it within 100 ms, without a reflex.
duration: 12.0
seed: 2
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 4.0, pose: start}
      - {t: 6.0, offset: [0.05, 0.0, -0.05]}
      - {t: 8.0, offset: [0.05, 0.0, -0.10]}    # below the block top: the spring presses down
      - {t: 10.0, offset: [0.05, 0.0, 0.0]}
events:
  # A block on the table under the palm: the hand reaches it before the wrist (the Panda's
  # link 6 hangs about 0.1 m below a palm-down hand) touches the table top.
  - {id: block, at: 0.0, action: spawn, object: block, shape: box, size: [0.12, 0.16, 0.12],
     mass: 0, xyz: [0.64, -0.25, 0.78]}
  - id: contact
    description: first touch of the table, seen by the avatar's sensor
    when: {signal: avatar/right/ft/wrench, component: norm, above: 3.0}
    action: mark
criteria:
  - {id: felt, type: feedback, side: right, min_force: 2.0, after: contact, within: 0.1,
     description: the operator's hand is pushed up by the rendered contact}
  - {id: gentle, type: no_reflex, arm: avatar/right}
  - {id: bounded-contact, type: signal, signal: avatar/right/ft/wrench, component: norm, max: 40.0}
  - {type: within_limits, arm: all}
