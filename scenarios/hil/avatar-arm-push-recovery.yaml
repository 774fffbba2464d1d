scenario: avatar-arm-push-recovery
description: >
  Safety-stop and recovery validation on the real avatar right Panda, before anyone works beside
  it. The modelled operator holds still with the right hand 5 cm forward; within the first 50 s
  a person pushes the real arm's hand down, firmly, once. The scenario waits for the arm's own
  reflex by condition, then demands that the arm recovers, re-initialises (the fade) and is back
  in teleoperation within 8 s, with the left arm undisturbed and no limit crossed. If nobody
  pushes, `back` fails ("event never fired"). Run it on the avatar PC with the arm in FCI mode:
  `hil run scenarios/hil/avatar-arm-push-recovery.yaml --rt`, after replacing the calibration
  file with the one `hil calibrate-ft` wrote for your sensor. The tests run it against the
  libfranka stand-in and an RDT emulator, with a scripted push in place of the person.
duration: 60.0
seed: 1
world: fixtures/worlds/bimanual.yaml
stations:
  avatar:
    arms: {right: "fci://172.16.0.2"}
    ft: {right: "hexe://192.168.1.1"}
    hands: {right: none}            # benched on its own (hil bench svh://...); add it once it passes
calibration: {avatar: {right: fixtures/calibration/avatar-right.yaml}}
link: {latency: 0.001}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, offset: [0.05, 0.0, 0.0]}
events:
  - id: pushed
    description: the arm's own reflex (robot mode 4 and above), whenever the person pushes
    when: {signal: avatar/right/arm/mode, component: 0, above: 3.5}
    action: mark
criteria:
  - {id: back, type: recovered, arm: avatar/right, after: pushed, within: 8.0,
     description: "recovered, faded in and tracking again"}
  - {id: left-unaffected, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
