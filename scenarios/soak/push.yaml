scenario: push
description: >
  The avatar's right palm is pushed down hard (60 N for 0.2 s): the arm stops in a reflex within
  20 ms, recovers automatically and teleoperates again; the left arm and the operator's arms
  carry on.
duration: 3.5
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
events:
  - {id: push, at: 1.0, action: push, body: avatar/right/palm, force: [0, 0, -60], duration: 0.2}
criteria:
  - {id: stops, type: reflex, arm: avatar/right, after: push, within: 0.02}
  - {id: back, type: recovered, arm: avatar/right, after: push, within: 2.3}
  - {id: left-carries-on, type: no_reflex, arm: avatar/left}
  - {id: operator-carries-on, type: no_reflex, arm: operator/right}
  - {type: within_limits, arm: all}
  - {id: right-ends-teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.3, 3.5], description: "2 = teleop: the arm ends teleoperating"}
  - {id: left-ends-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.3, 3.5], description: "2 = teleop: the arm ends teleoperating"}
