scenario: glove-brake-contact
description: >
  The avatar's right hand closes on a can clamped to the table (static: it cannot be knocked
  over, so the fingers stall on it). When the SVH's finger motors meet resistance (current;
  the middle finger lands on the can's top first), the glove brakes engage so the operator
  feels the contact; opening the hand releases the brakes. Grasping a free object is
  grasp-carry-bar's business.
duration: 14.0
seed: 13
world: fixtures/worlds/bimanual.yaml
events:
  - {id: can, at: 0.0, action: spawn, object: soda_can, shape: cylinder, radius: 0.033, length: 0.12,
     mass: 0.0, xyz: [0.69, -0.25, 0.78]}
  - id: touch
    description: the middle finger's motor current (SVH channel 4, Middle_Distal) rises at contact
    when: {signal: avatar/right/hand/current, component: 4, above: 0.25}
    action: mark
  - {id: open, at: 11.0, action: mark}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.5, pose: start}
      - {t: 6.0, offset: [0.07, 0.0, -0.04]}    # palm over the can, fingers beyond it
      - {t: 8.5, offset: [0.07, 0.0, -0.04]}
      - {t: 10.0, offset: [0.07, 0.0, 0.06]}    # lift
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 6.5, flexion: 0.0}
      - {t: 8.0, flexion: [0.5, 0.9, 0.9, 0.9, 0.9]}
      - {t: 11.0, flexion: [0.5, 0.9, 0.9, 0.9, 0.9]}
      - {t: 12.0, flexion: 0.0}
criteria:
  - {id: brake-on, type: brake, side: right, finger: middle, engaged: true, after: touch, within: 0.05}
  - {id: brake-off, type: brake, side: right, finger: middle, engaged: false, after: open, within: 1.0}
  - {type: within_limits, arm: all}
