scenario: table-contact-feedback-emulated
description: >
  scenarios/ci/table-contact-feedback.yaml with the avatar's right wrist sensor and left hand
  behind their real drivers: the HEX-E over RDT/UDP and the SIH over SMP/CAN. Run with
  `hil run --emulate`: each talks to its wire emulator, backed by the simulated device, and the
  scenario must pass as with sim (tests/cli/emulated_scenarios.sh compares the two).
duration: 12.0
seed: 2
world: fixtures/worlds/bimanual.yaml
stations:
  avatar: {ft: {right: "hexe://127.0.0.1:30151"}, hands: {left: "smp+can://can0?module=12"}}
calibration: {avatar: {right: fixtures/calibration/avatar-right.yaml}}  # a real sensor needs one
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
