scenario: moving-obstacle
description: >
  A box swings into the avatar's right forearm while the operator holds still. The collision is
  detected (reflex) within 50 ms of first contact, the arm recovers, and no limit is crossed.
duration: 20.0
seed: 12
world: fixtures/worlds/bimanual.yaml
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, offset: [0.20, 0.0, 0.05]}
events:
  - {id: obstacle, at: 4.0, action: spawn, object: obstacle, shape: box, size: [0.1, 0.1, 0.1],
     mass: 0, xyz: [0.45, -0.60, 0.95]}
  - {id: sweep, at: 5.0, action: move, object: obstacle, xyz: [0.45, -0.30, 0.95], duration: 2.0,
     description: "into the forearm's path, not through the arm"}
  - {id: hit, when: {signal: avatar/right/arm/tau_ext, component: norm, above: 8.0}, action: mark,
     description: first contact of the box with the arm}
  - {id: away, at: 8.0, action: move, object: obstacle, xyz: [0.45, -0.30, 1.60], duration: 0.5,
     description: lifted clear (sweeping back would hit the arm again)}
criteria:
  - {id: detects, type: reflex, arm: avatar/right, after: hit, within: 0.05}
  - {id: back, type: recovered, arm: avatar/right, after: hit, within: 10.0}
  - {type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
