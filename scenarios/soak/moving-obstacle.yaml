scenario: moving-obstacle
description: >
  A box sweeps into the avatar's right forearm while the operator holds still: the collision is
  detected (reflex) within 50 ms of first contact, the box is lifted clear, the arm recovers and
  teleoperates again, and no limit is crossed.
duration: 4.5
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
events:
  - {id: obstacle, at: 0.0, action: spawn, object: obstacle, shape: box, size: [0.1, 0.1, 0.1],
     mass: 0, xyz: [0.45, -0.60, 0.95]}
  - {id: sweep, at: 0.6, action: move, object: obstacle, xyz: [0.45, -0.30, 0.95], duration: 1.0,
     description: "into the forearm's path, not through the arm"}
  - {id: hit, when: {signal: avatar/right/arm/tau_ext, component: norm, above: 8.0}, action: mark,
     description: first contact of the box with the arm}
  - {id: away, at: 1.8, action: move, object: obstacle, xyz: [0.45, -0.30, 1.60], duration: 0.3,
     description: lifted clear (sweeping back would hit the arm again)}
criteria:
  - {id: detects, type: reflex, arm: avatar/right, after: hit, within: 0.05}
  - {id: back, type: recovered, arm: avatar/right, after: hit, within: 3.0}
  - {id: left-carries-on, type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [4.3, 4.5], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [4.3, 4.5], description: "2 = teleop: the arm ends teleoperating"}
