scenario: gloves-grasp-carry
description: >
  The real right SenseGlove against everything else simulated: the glove mapping and the haptic
  brakes when the simulated avatar hand (SVH) grasps a simulated tube (scenarios/ci/
  grasp-carry-bar.yaml's). The modelled operator moves the palm over the tube, down, up and
  sideways; the person wearing the glove keeps the hand open until the palm is down (5.5 s),
  closes it around an imagined 30 mm tube by 7 s, and holds it closed to the end. The brake on
  the index finger must engage when the simulated fingers press on the tube, and the tube must
  move with the hand. Needs hil built with SGCore (-DSGCORE_ROOT) and SenseCom running.
duration: 13.0
seed: 21
world: fixtures/worlds/bimanual.yaml
stations:
  operator: {gloves: {right: "senseglove://right"}}
events:
  - {id: stand-a, at: 0.0, action: spawn, object: stand_a, shape: box, size: [0.04, 0.03, 0.10],
     mass: 0.0, xyz: [0.622, -0.33, 0.765]}
  - {id: stand-b, at: 0.0, action: spawn, object: stand_b, shape: box, size: [0.04, 0.03, 0.10],
     mass: 0.0, xyz: [0.622, -0.13, 0.765]}
  - {id: bar, at: 0.0, action: spawn, object: bar, shape: cylinder, radius: 0.015, length: 0.24,
     mass: 0.2, xyz: [0.622, -0.23, 0.83], rpy: [1.5708, 0, 0]}
  - id: touch
    description: the index finger's distal motor current (SVH channel 2) rises on the tube
    when: {signal: avatar/right/hand/current, component: 2, above: 0.25}
    action: mark
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, pose: start}
      - {t: 5.0, offset: [0.0, 0.0, -0.071]}
      - {t: 7.5, offset: [0.0, 0.0, -0.071]}
      - {t: 9.5, offset: [0.0, 0.0, 0.01]}
      - {t: 11.0, offset: [0.0, 0.09, 0.01]}
criteria:
  - {id: brakes-on, type: brake, side: right, finger: index, engaged: true, after: touch, within: 0.05}
  - {id: held, type: grasp, object: bar, hand: avatar/right, during: [8.0, 13.0]}
  - {type: within_limits, arm: all}
